use decochain::cli::*;

/// A report that fails after its computation (the failure the report test injects through
/// the library) exits with status 1, as a failed run does.
#[test]
fn a_failed_report_exits_1() {
    let failed = CliError::Report(decochain::report::ReportError::InjectedFailure(
        "figure4".into(),
    ));
    assert_eq!(failed.status(), 1);
    assert!(failed.to_string().contains("figure4"), "{failed}");
}
