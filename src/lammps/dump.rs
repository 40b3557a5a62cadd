//! Reading a LAMMPS custom dump (`id x vx fx`, sorted by id, with the time), one sample at a
//! time: a dump of a long run need not fit in memory twice.
//!
//! The format, per sample:
//! ```text
//! ITEM: TIME
//! 0.1
//! ITEM: TIMESTEP
//! 100
//! ITEM: NUMBER OF ATOMS
//! 99
//! ITEM: BOX BOUNDS ss ff ff
//! xlo xhi
//! ylo yhi
//! zlo zhi
//! ITEM: ATOMS id x vx fx
//! 1 2.0713030923836482 -0.0092527232130399546 0
//! ...
//! ```

use super::LammpsError;
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

/// One sample of every atom, in LAMMPS's units, indexed by atom id - 1.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The step number.
    pub step: u64,
    /// The time (`ITEM: TIME`), when the dump gives it.
    pub time: Option<f64>,
    /// Centre positions along the chain.
    pub x: Vec<f64>,
    /// Velocities.
    pub v: Vec<f64>,
    /// Forces.
    pub f: Vec<f64>,
}

/// A dump being read.
pub struct Dump {
    path: PathBuf,
    lines: std::io::Lines<BufReader<File>>,
    line: usize,
}

impl Dump {
    /// Opens a dump.
    ///
    /// # Errors
    /// [`LammpsError::Read`] when it cannot be opened.
    pub fn open(path: &Path) -> Result<Dump, LammpsError> {
        let file = File::open(path).map_err(|e| LammpsError::Read {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        Ok(Dump {
            path: path.to_path_buf(),
            lines: BufReader::new(file).lines(),
            line: 0,
        })
    }

    fn format_error(&self, reason: impl Into<String>) -> LammpsError {
        LammpsError::DumpFormat {
            path: self.path.clone(),
            line: self.line,
            reason: reason.into(),
        }
    }

    fn next_line(&mut self) -> Result<Option<String>, LammpsError> {
        match self.lines.next() {
            None => Ok(None),
            Some(Ok(l)) => {
                self.line += 1;
                Ok(Some(l))
            }
            Some(Err(e)) => Err(self.format_error(e.to_string())),
        }
    }

    /// The next line, which must exist (the sample has begun).
    fn required(&mut self, what: &str) -> Result<String, LammpsError> {
        self.next_line()?
            .ok_or_else(|| self.format_error(format!("ends inside a sample, expected {what}")))
    }

    fn number<T: std::str::FromStr>(&self, text: &str, what: &str) -> Result<T, LammpsError> {
        text.trim()
            .parse()
            .map_err(|_| self.format_error(format!("{what}: '{}' is not a number", text.trim())))
    }

    /// The next sample, `None` at the end of the dump.
    ///
    /// # Errors
    /// [`LammpsError::DumpFormat`] for a sample that is not in the format above, has other
    /// columns, misses atoms, or is cut off.
    pub fn next_frame(&mut self) -> Result<Option<Frame>, LammpsError> {
        let Some(mut header) = self.next_line()? else {
            return Ok(None);
        };
        let mut time = None;
        if header.trim() == "ITEM: TIME" {
            let t = self.required("the time")?;
            time = Some(self.number(&t, "time")?);
            header = self.required("ITEM: TIMESTEP")?;
        }
        if header.trim() != "ITEM: TIMESTEP" {
            return Err(self.format_error(format!("'{}', expected ITEM: TIMESTEP", header.trim())));
        }
        let step = self.required("the step")?;
        let step: u64 = self.number(&step, "step")?;
        if self.required("ITEM: NUMBER OF ATOMS")?.trim() != "ITEM: NUMBER OF ATOMS" {
            return Err(self.format_error("expected ITEM: NUMBER OF ATOMS"));
        }
        let atoms = self.required("the number of atoms")?;
        let atoms: usize = self.number(&atoms, "number of atoms")?;
        if !self
            .required("ITEM: BOX BOUNDS")?
            .starts_with("ITEM: BOX BOUNDS")
        {
            return Err(self.format_error("expected ITEM: BOX BOUNDS"));
        }
        for _ in 0..3 {
            self.required("the box bounds")?;
        }
        let columns = self.required("ITEM: ATOMS")?;
        if columns.split_whitespace().collect::<Vec<_>>()
            != ["ITEM:", "ATOMS", "id", "x", "vx", "fx"]
        {
            return Err(self.format_error(format!(
                "'{}', expected ITEM: ATOMS id x vx fx",
                columns.trim()
            )));
        }
        let mut frame = Frame {
            step,
            time,
            x: vec![f64::NAN; atoms],
            v: vec![f64::NAN; atoms],
            f: vec![f64::NAN; atoms],
        };
        for _ in 0..atoms {
            let line = self.required("an atom's line")?;
            let mut fields = line.split_whitespace();
            let mut next = |what: &str| {
                fields
                    .next()
                    .ok_or_else(|| self.format_error(format!("atom line cut off before {what}")))
            };
            let (id, x, v, f) = (next("id")?, next("x")?, next("vx")?, next("fx")?);
            let id: usize = self.number(id, "id")?;
            if id == 0 || id > atoms || !frame.x[id - 1].is_nan() {
                return Err(
                    self.format_error(format!("atom id {id}, expected each of 1..={atoms} once"))
                );
            }
            frame.x[id - 1] = self.number(x, "x")?;
            frame.v[id - 1] = self.number(v, "vx")?;
            frame.f[id - 1] = self.number(f, "fx")?;
        }
        Ok(Some(frame))
    }
}
