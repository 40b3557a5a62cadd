use decochain::report::plot::*;

fn sample() -> Figure {
    Figure {
        label: "test".into(),
        printed: Some("Fig. 0".into()),
        caption: "a sine, exact and theory".into(),
        panels: vec![Panel::new("", "t", "v")
            .with(Series::new(
                "exact",
                Style::Solid,
                0,
                (0..50)
                    .map(|i| (i as f64, (i as f64 / 8.0).sin()))
                    .collect(),
            ))
            .with(Series::new(
                "theory, dashed",
                Style::Dashed,
                1,
                vec![(0.0, 0.0), (49.0, 1.0)],
            ))],
    }
}

/// The legend is drawn below the plot, outside the data: every name is a text element
/// whose baseline lies under the plot area (which ends at `HEIGHT`).
#[test]
fn the_legend_lies_below_the_plot() {
    let svg = sample().svg().unwrap();
    for name in ["exact", "theory, dashed"] {
        let at = svg
            .find(&format!(">\n{name}\n</text>"))
            .unwrap_or_else(|| panic!("{name} not drawn"));
        let element = &svg[svg[..at].rfind("<text").unwrap()..at];
        let y: f64 = element
            .split("y=\"")
            .nth(1)
            .and_then(|rest| rest.split('"').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no y in {element}"));
        assert!(y > HEIGHT as f64, "{name} at y = {y}, inside the plot");
    }
}

#[test]
fn csv_holds_exactly_the_plotted_points() {
    let f = sample();
    let csv = f.csv();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows[0], "panel,series,style,x,y");
    assert_eq!(rows.len(), 1 + 50 + 2);
    assert!(rows[51].starts_with("1,\"theory, dashed\",Dashed,0e0,0e0"));
}

#[test]
fn svg_names_the_figure_and_its_axes() {
    let svg = sample().svg().unwrap();
    assert!(svg.starts_with("<svg"));
    assert!(svg.contains("Fig. 0 (test)"));
    assert!(svg.contains(">\nt\n</text>") && svg.contains(">\nv\n</text>"));
    assert!(svg.contains("stroke-dasharray") || svg.matches("<polyline").count() >= 1);
}

#[test]
fn an_empty_panel_is_an_error() {
    let mut f = sample();
    f.panels[0].series.clear();
    assert!(matches!(f.svg(), Err(PlotError::Empty { .. })));
}
