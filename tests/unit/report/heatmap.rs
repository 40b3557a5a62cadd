use decochain::report::heatmap::*;

fn map() -> Heatmap {
    // z = x * y on x = 1, 2, 3 and y = 1, 2: above level 2.5 where x y > 2.5.
    Heatmap {
        label: "map".into(),
        caption: "test".into(),
        x_label: "x".into(),
        y_label: "y".into(),
        z_label: "z".into(),
        x: vec![1.0, 2.0, 3.0],
        y: vec![1.0, 2.0],
        z: vec![vec![1.0, 2.0, 3.0], vec![2.0, 4.0, 6.0]],
        level: 2.5,
    }
}

#[test]
fn cell_edges_are_midpoints() {
    assert_eq!(edges(&[1.0, 2.0, 4.0]), vec![0.5, 1.5, 3.0, 5.0]);
}

#[test]
fn the_contour_separates_cells_above_and_below_the_level() {
    // Row y = 1: 1, 2 | 3 (vertical edge at x = 2.5); row y = 2: 2 | 4, 6 (edge at
    // x = 1.5); column x = 2: 2 below, 4 above (horizontal edge at y = 1.5).
    let segs = map().contour_segments();
    assert_eq!(segs.len(), 3);
    assert!(segs.contains(&((2.5, 0.5), (2.5, 1.5))));
    assert!(segs.contains(&((1.5, 1.5), (1.5, 2.5))));
    assert!(segs.contains(&((1.5, 1.5), (2.5, 1.5))));
}

#[test]
fn renders_and_writes_its_grid() {
    let m = map();
    let svg = m.svg().unwrap();
    assert!(svg.contains("<rect"));
    // The colour bar is labelled with the quantity, and the contour's key is beside it.
    assert!(svg.contains("\nz\n"), "{svg}");
    assert!(svg.contains("level 2.5"));
    assert_eq!(m.csv().lines().count(), 1 + 6);
    let mut ragged = map();
    ragged.z[1].pop();
    assert!(ragged.svg().is_err());
}

/// Rows at whole numbers (a count such as small granules per gap) get labels at whole numbers
/// only; rows at fractions keep the axis's own labels.
#[test]
fn whole_number_rows_are_labelled_at_whole_numbers_only() {
    let labels = |m: &Heatmap| -> Vec<String> {
        let svg = m.svg().unwrap();
        let lines: Vec<&str> = svg.lines().collect();
        // An axis label is the line after a `text-anchor="end"` text element (the y axis).
        lines
            .windows(2)
            .filter(|w| w[0].contains("text-anchor=\"end\"") && w[0].starts_with("<text"))
            .map(|w| w[1].trim().to_string())
            .collect()
    };
    let whole = labels(&map());
    assert!(
        whole.iter().any(|l| l == "1") && whole.iter().any(|l| l == "2"),
        "{whole:?}"
    );
    assert!(!whole.iter().any(|l| l.contains('.')), "{whole:?}");
    let mut fractional = map();
    fractional.y = vec![1.5, 2.5];
    let kept = labels(&fractional);
    assert!(kept.iter().any(|l| l.contains('.')), "{kept:?}");
}
