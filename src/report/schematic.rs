//! The schematics of the paper (Figs. 4, 7, 10): a chain drawn to scale, granules as touching
//! circles in chain order, large and small in different colours.

use super::plot::PlotError;
use crate::chain::Kind;
use plotters::prelude::*;

/// A chain drawn to scale.
#[derive(Debug, Clone, PartialEq)]
pub struct Schematic {
    /// File stem and the paper's label.
    pub label: String,
    /// The printed figure number.
    pub printed: String,
    /// What it shows.
    pub caption: String,
    /// Radii in chain order.
    pub radii: Vec<f64>,
    /// Kinds in chain order.
    pub kinds: Vec<Kind>,
    /// A label under each granule (its mass, say); empty for none.
    pub labels: Vec<String>,
}

/// Pixels per unit of length (the large radius is 1).
const SCALE: f64 = 40.0;
const MARGIN: f64 = 20.0;
const TITLE: f64 = 30.0;

impl Schematic {
    /// A schematic of the chain with `radii` and `kinds`.
    pub fn new(label: &str, printed: &str, caption: &str, radii: &[f64], kinds: &[Kind]) -> Self {
        Schematic {
            label: label.into(),
            printed: printed.into(),
            caption: caption.into(),
            radii: radii.to_vec(),
            kinds: kinds.to_vec(),
            labels: Vec::new(),
        }
    }

    /// The same with `labels` written under the granules.
    pub fn with_labels(mut self, labels: Vec<String>) -> Self {
        self.labels = labels;
        self
    }

    /// Centre positions of touching granules, the first touching x = 0.
    pub fn centres(&self) -> Vec<f64> {
        let mut x = 0.0;
        let mut previous = 0.0;
        self.radii
            .iter()
            .map(|&r| {
                x += previous + r;
                previous = r;
                x
            })
            .collect()
    }

    /// The CSV of what is drawn: `granule,kind,centre,radius`.
    pub fn csv(&self) -> String {
        let mut out = String::from("granule,kind,centre,radius\n");
        for (i, (c, r)) in self.centres().iter().zip(&self.radii).enumerate() {
            out.push_str(&format!("{},{},{c:e},{r:e}\n", i + 1, self.kinds[i].name()));
        }
        out
    }

    /// The SVG document.
    ///
    /// # Errors
    /// [`PlotError::Draw`] when drawing fails.
    pub fn svg(&self) -> Result<String, PlotError> {
        let centres = self.centres();
        let length = centres
            .last()
            .zip(self.radii.last())
            .map_or(0.0, |(c, r)| c + r);
        let height_units = 2.0 * self.radii.iter().copied().fold(0.0, f64::max);
        let title = format!("{} ({}): {}", self.printed, self.label, self.caption);
        // Wide enough for the chain and for the title (about 7 px per character at 14 px).
        let title_width = 2.0 * MARGIN + 7.0 * title.chars().count() as f64;
        let width = (2.0 * MARGIN + SCALE * length).max(title_width).ceil() as u32;
        let label_room = if self.labels.is_empty() { 0.0 } else { 24.0 };
        let height = (2.0 * MARGIN + TITLE + SCALE * height_units + label_room).ceil() as u32;
        let mut buffer = String::new();
        let err = |e: &dyn std::fmt::Display| PlotError::Draw {
            figure: self.label.clone(),
            message: e.to_string(),
        };
        {
            let root =
                SVGBackend::with_string(&mut buffer, (width.max(400), height)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| err(&e))?;
            root.draw(&Text::new(
                title,
                (MARGIN as i32, (MARGIN / 2.0) as i32),
                ("sans-serif", 14),
            ))
            .map_err(|e| err(&e))?;
            let axis = MARGIN + TITLE + SCALE * height_units / 2.0;
            for ((c, r), kind) in centres.iter().zip(&self.radii).zip(&self.kinds) {
                let colour = match kind {
                    Kind::Large => RGBColor(0, 114, 178),
                    Kind::Small => RGBColor(213, 94, 0),
                };
                let centre = ((MARGIN + SCALE * c).round() as i32, axis.round() as i32);
                let radius = (SCALE * r).round().max(1.0) as u32;
                root.draw(&Circle::new(centre, radius, colour.mix(0.35).filled()))
                    .map_err(|e| err(&e))?;
                root.draw(&Circle::new(centre, radius, colour.stroke_width(1)))
                    .map_err(|e| err(&e))?;
            }
            let below = (axis + SCALE * height_units / 2.0 + 8.0).round() as i32;
            for (c, label) in centres.iter().zip(&self.labels) {
                let x = (MARGIN + SCALE * c - 3.0 * label.chars().count() as f64).round() as i32;
                root.draw(&Text::new(label.as_str(), (x, below), ("sans-serif", 12)))
                    .map_err(|e| err(&e))?;
            }
            root.present().map_err(|e| err(&e))?;
        }
        Ok(buffer)
    }
}
