use decochain::budget::Watchdog;
use decochain::hard_cases::no_missed_event::*;
use decochain::integrate::EventKind;

fn watch(lists: Vec<Vec<(f64, EventKind)>>) -> Watch {
    let mut w = Watch::new(lists.len() + 1, Watchdog::unlimited());
    w.per_contact = lists;
    w
}

#[test]
fn runs_that_agree_match_every_event() {
    let a = watch(vec![
        vec![(1.0, EventKind::Onset), (2.0, EventKind::Release)],
        vec![(1.5, EventKind::Onset)],
    ]);
    let mut b = a.clone();
    b.per_contact[0][1].0 += 1e-9;
    let agree = compare(&a, &b, f64::INFINITY).unwrap();
    assert_eq!(agree.horizon, f64::INFINITY);
    assert_eq!(agree.matched, 3);
}

#[test]
fn a_missed_event_is_named_and_a_separation_is_not_one() {
    let a = watch(vec![vec![
        (1.0, EventKind::Onset),
        (2.0, EventKind::Release),
        (3.0, EventKind::Onset),
    ]]);
    // The capped run sees an extra onset-release pair at 1.5: the run missed it.
    let b = watch(vec![vec![
        (1.0, EventKind::Onset),
        (1.5, EventKind::Release),
        (1.6, EventKind::Onset),
        (2.0, EventKind::Release),
    ]]);
    let e = compare(&a, &b, f64::INFINITY).unwrap_err();
    assert!(e.contains("missed event"), "{e}");
    // Same kinds, times drifted apart at t = 2: separation, not a miss.
    let mut c = a.clone();
    c.per_contact[0][1].0 = 2.1;
    c.per_contact[0][2].0 = 3.2;
    let agree = compare(&a, &c, f64::INFINITY).unwrap();
    assert_eq!((agree.horizon, agree.matched), (2.0, 1));
}

#[test]
fn past_the_cut_a_shorter_run_misses_nothing() {
    let a = watch(vec![vec![
        (1.0, EventKind::Onset),
        (5.0, EventKind::Release),
    ]]);
    let b = watch(vec![vec![(1.0, EventKind::Onset)]]);
    assert!(compare(&a, &b, f64::INFINITY).is_err());
    let agree = compare(&a, &b, 4.0).unwrap();
    assert_eq!((agree.horizon, agree.matched), (4.0, 1));
}

fn check(capped: Option<CappedRun>) -> EventCheck {
    EventCheck {
        max_approach: 1.0,
        shortest_contact: 1.0,
        cap: 0.05,
        longest_step: 0.5,
        physical_events: 10,
        round_off: 0,
        capped,
        stop: "last_contact_opened".into(),
        budget_stopped: false,
    }
}

fn capped() -> CappedRun {
    CappedRun {
        stop: "last_contact_opened".into(),
        stopped: None,
        t_reached: 100.0,
        steps: 2000,
        longest_step: 0.05,
        physical_events: 10,
        round_off: 0,
        agree_until: None,
        matched: 10,
        missed: None,
    }
}

#[test]
fn the_verdict_names_each_failure() {
    assert!(check(None).verdict().is_ok());
    assert!(check(Some(capped())).verdict().is_ok());
    let mut c = capped();
    c.longest_step = 0.06;
    assert!(check(Some(c)).verdict().unwrap_err().contains("step"));
    let mut c = capped();
    c.stop = "step_budget".into();
    assert!(check(Some(c)).verdict().is_err());
    let mut c = capped();
    c.physical_events = 11;
    assert!(check(Some(c)).verdict().unwrap_err().contains("counts"));
    let mut c = capped();
    c.physical_events = 11;
    c.agree_until = Some(50.0);
    assert!(check(Some(c)).verdict().is_ok());
    let mut c = capped();
    c.missed = Some("missed event before separation: x".into());
    assert!(check(Some(c)).verdict().unwrap_err().contains("missed"));
}
