//! Figures as data: panels of named series, rendered to SVG with plotters' SVG backend (no
//! system font library: plotters' naive text layout) and to a CSV of exactly the plotted points.
//!
//! A [`Figure`] is pure data, so the report renders what the claims measured and a test can
//! check a figure's content without parsing SVG.

use plotters::prelude::*;
use std::fmt::Write as _;

/// How a series is drawn. The paper's convention: exact dynamics solid, theory dashed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A solid line (exact dynamics).
    Solid,
    /// A dashed line (theory).
    Dashed,
    /// Markers only (numerical points).
    Points,
    /// A thin horizontal or vertical reference line (a threshold, a marked value).
    Reference,
}

/// One named series of points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend entry.
    pub name: String,
    /// The points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub style: Style,
    /// Index into the palette: series sharing a colour belong together (exact and theory of
    /// the same granule, say).
    pub colour: usize,
}

impl Series {
    /// A series named `name` drawn as `style` in palette colour `colour`.
    pub fn new(
        name: impl Into<String>,
        style: Style,
        colour: usize,
        points: Vec<(f64, f64)>,
    ) -> Self {
        Series {
            name: name.into(),
            points,
            style,
            colour,
        }
    }
}

/// One panel: axes, their labels, and series.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Panel title (empty for a single-panel figure).
    pub title: String,
    /// x-axis label, with the paper's symbol.
    pub x_label: String,
    /// y-axis label, with the paper's symbol.
    pub y_label: String,
    /// The series.
    pub series: Vec<Series>,
    /// Whether the legend is drawn (off for figures with dozens of series).
    pub legend: bool,
}

impl Panel {
    /// An empty panel with axis labels.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            legend: true,
        }
    }

    /// Adds a series.
    pub fn with(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// The series named in the legend, in order (none when the legend is off).
    fn legend_entries(&self) -> impl Iterator<Item = &Series> {
        self.series
            .iter()
            .filter(move |s| self.legend && !s.name.is_empty())
    }

    /// The legend's columns under a panel: how many, and the width of one, from the longest
    /// name; `None` without a legend.
    fn legend_columns(&self) -> Option<(usize, i32)> {
        let longest = self
            .legend_entries()
            .map(|s| s.name.chars().count())
            .max()?;
        let column = GLYPH + 10 + LEGEND_CHAR_WIDTH * longest as i32 + 24;
        let usable = PANEL_WIDTH as i32 - LEGEND_LEFT;
        Some(((usable / column).max(1) as usize, column))
    }

    /// Lines of the legend under a panel.
    fn legend_lines(&self) -> u32 {
        let entries = self.legend_entries().count();
        self.legend_columns()
            .map_or(0, |(columns, _)| entries.div_ceil(columns) as u32)
    }

    fn bounds(&self) -> Option<((f64, f64), (f64, f64))> {
        let mut pts = self
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|(x, y)| x.is_finite() && y.is_finite());
        let &(x0, y0) = pts.next()?;
        let (mut xr, mut yr) = ((x0, x0), (y0, y0));
        for &(x, y) in pts {
            xr = (xr.0.min(x), xr.1.max(x));
            yr = (yr.0.min(y), yr.1.max(y));
        }
        Some((padded(xr, 0.0), padded(yr, 0.05)))
    }
}

fn padded((lo, hi): (f64, f64), fraction: f64) -> (f64, f64) {
    let span = hi - lo;
    if span <= 0.0 {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        return (lo - d, hi + d);
    }
    (lo - fraction * span, hi + fraction * span)
}

/// A figure of the report: the paper's label and printed number, a caption, its panels.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File stem and the paper's `\label` (`figure6`), or a name for a figure beyond the paper.
    pub label: String,
    /// The printed figure number (`Fig. 8`), `None` for figures beyond the paper.
    pub printed: Option<String>,
    /// What it shows.
    pub caption: String,
    /// Panels, side by side.
    pub panels: Vec<Panel>,
}

/// Errors while rendering a figure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A panel has no finite point.
    #[error("figure {figure}: panel {panel} has no finite point to plot")]
    Empty { figure: String, panel: usize },
    /// plotters failed.
    #[error("figure {figure}: drawing failed: {message}")]
    Draw { figure: String, message: String },
}

const PANEL_WIDTH: u32 = 720;
#[doc(hidden)]
pub const HEIGHT: u32 = 480;
/// Height of one legend entry, in pixels. The legend is drawn below each panel's plot, outside
/// its data: one entry per line, so that no name is cut.
const LEGEND_LINE: u32 = 18;
/// Space above and below the legend's entries.
const LEGEND_PAD: u32 = 10;
/// A generous width of one character of the legend's 14-pixel font, for its columns.
const LEGEND_CHAR_WIDTH: i32 = 8;
/// Where the legend's entries start, from a panel's left edge (under the plot's y axis).
const LEGEND_LEFT: i32 = 72;
/// Width of a legend glyph.
const GLYPH: i32 = 24;

/// The palette (colour-blind safe, after Okabe and Ito).
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
];

fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

impl Figure {
    /// The figure's title line: "Fig. 8 (figure6): caption".
    pub fn title(&self) -> String {
        match &self.printed {
            Some(p) => format!("{p} ({}): {}", self.label, self.caption),
            None => format!("{}: {}", self.label, self.caption),
        }
    }

    /// The CSV of exactly the plotted data: `panel,series,style,x,y`, one row per point.
    pub fn csv(&self) -> String {
        let mut out = String::from("panel,series,style,x,y\n");
        for (p, panel) in self.panels.iter().enumerate() {
            for s in &panel.series {
                for (x, y) in &s.points {
                    let _ = writeln!(
                        out,
                        "{},{},{:?},{x:e},{y:e}",
                        p + 1,
                        csv_field(&s.name),
                        s.style
                    );
                }
            }
        }
        out
    }

    /// The SVG document.
    ///
    /// # Errors
    /// [`PlotError`] for a panel without finite points or a drawing failure.
    pub fn svg(&self) -> Result<String, PlotError> {
        if let Some(i) = self.panels.iter().position(|p| p.bounds().is_none()) {
            return Err(PlotError::Empty {
                figure: self.label.clone(),
                panel: i + 1,
            });
        }
        let mut buffer = String::new();
        let width = PANEL_WIDTH * self.panels.len().max(1) as u32;
        // The same legend height under every panel, so that their plots line up.
        let lines = self
            .panels
            .iter()
            .map(Panel::legend_lines)
            .max()
            .unwrap_or(0);
        let legend = if lines > 0 {
            lines * LEGEND_LINE + 2 * LEGEND_PAD
        } else {
            0
        };
        {
            let root =
                SVGBackend::with_string(&mut buffer, (width, HEIGHT + legend)).into_drawing_area();
            let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
                figure: self.label.clone(),
                message: e.to_string(),
            };
            root.fill(&WHITE).map_err(|e| draw_err(&e))?;
            let root = root
                .titled(&self.title(), ("sans-serif", 20))
                .map_err(|e| draw_err(&e))?;
            let areas = root.split_evenly((1, self.panels.len().max(1)));
            for (i, (panel, area)) in self.panels.iter().zip(areas.iter()).enumerate() {
                let plot_height = area.dim_in_pixel().1.saturating_sub(legend);
                let (plot, below) = area.split_vertically(plot_height);
                self.draw_panel(i, panel, &plot).map_err(|e| draw_err(&e))?;
                draw_legend(panel, &below).map_err(|e| draw_err(&e))?;
            }
            root.present().map_err(|e| draw_err(&e))?;
        }
        Ok(buffer)
    }

    fn draw_panel(
        &self,
        index: usize,
        panel: &Panel,
        area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    ) -> Result<(), Box<dyn std::error::Error + '_>> {
        let ((x0, x1), (y0, y1)) = panel.bounds().ok_or_else(|| PlotError::Empty {
            figure: self.label.clone(),
            panel: index + 1,
        })?;
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 17))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc(&panel.x_label)
            .y_desc(&panel.y_label)
            .light_line_style(WHITE)
            .axis_desc_style(("sans-serif", 17))
            .label_style(("sans-serif", 14))
            .draw()?;
        for s in &panel.series {
            let c = colour(s.colour);
            let pts = s
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite());
            match s.style {
                Style::Solid => chart.draw_series(LineSeries::new(pts, c.stroke_width(2)))?,
                Style::Dashed => {
                    chart.draw_series(DashedLineSeries::new(pts, 8, 5, c.stroke_width(2)))?
                }
                Style::Reference => chart.draw_series(DashedLineSeries::new(
                    pts,
                    3,
                    3,
                    BLACK.mix(0.6).stroke_width(1),
                ))?,
                Style::Points => chart.draw_series(pts.map(|p| Circle::new(p, 3, c.filled())))?,
            };
        }
        Ok(())
    }
}

/// The legend of `panel` in `area` (below its plot): a glyph of each named series' style and
/// colour, and its name, in as many columns as the longest name leaves room for.
fn draw_legend(
    panel: &Panel,
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
) -> Result<(), Box<dyn std::error::Error>> {
    let Some((columns, column)) = panel.legend_columns() else {
        return Ok(());
    };
    for (k, s) in panel.legend_entries().enumerate() {
        let x = LEGEND_LEFT + (k % columns) as i32 * column;
        let y = (LEGEND_PAD + (k / columns) as u32 * LEGEND_LINE + LEGEND_LINE / 2) as i32;
        let c = colour(s.colour);
        let dash = |a: i32, b: i32, style: ShapeStyle| {
            PathElement::new(vec![(x + a, y), (x + b, y)], style)
        };
        match s.style {
            Style::Points => area.draw(&Circle::new((x + GLYPH / 2, y), 3, c.filled()))?,
            Style::Solid => area.draw(&dash(0, GLYPH, c.stroke_width(2)))?,
            Style::Dashed => {
                area.draw(&dash(0, 9, c.stroke_width(2)))?;
                area.draw(&dash(15, GLYPH, c.stroke_width(2)))?;
            }
            Style::Reference => {
                for a in [0, 8, 16] {
                    area.draw(&dash(a, a + 4, BLACK.mix(0.6).stroke_width(1)))?;
                }
            }
        }
        area.draw(&Text::new(
            s.name.as_str(),
            (x + GLYPH + 10, y - 7),
            ("sans-serif", 14),
        ))?;
    }
    Ok(())
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
