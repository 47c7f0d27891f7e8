//! The Vulkan drivers a machine's setup made available beside the system's, by stable
//! name (`lavapipe-22`, `lavapipe-25`, `swiftshader`), and the environment that selects
//! one.
//!
//! `scripts/drivers.sh` (run by `scripts/setup.sh`) unpacks the drivers outside the
//! system's folders and lists them in `drivers.tsv`, one per line, tab-separated:
//! `name, status (ok | missing), ICD manifest, library folder, version, note`. A driver
//! is chosen by the loader's `VK_DRIVER_FILES` (only that manifest is loaded) and, for
//! one that needs newer libraries than the system's, `LD_LIBRARY_PATH`. Both must be in
//! the environment before the process starts (the dynamic linker reads the library path
//! once), so a program that is asked for a driver runs itself again with
//! [`Driver::env`] set; [`SELECTED_ENV`] tells the second run that it is the one.
//!
//! The list is found through [`DRIVERS_ENV`], or else in `.cache/drivers/` of the
//! current folder or one above it (tests run in their crate's folder), or above the
//! running executable.

use std::path::{Path, PathBuf};

/// The stable names, in the order reports list them.
pub const NAMES: [&str; 3] = ["lavapipe-22", "lavapipe-25", "swiftshader"];

/// Names the folder holding `drivers.tsv` (overrides the search).
pub const DRIVERS_ENV: &str = "VKENGINE_DRIVERS";

/// Set to a driver's name in the environment of a run that selected it.
pub const SELECTED_ENV: &str = "VKENGINE_DRIVER";

/// What went wrong finding or reading the list, or with the driver asked for.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DriverError {
    /// The list could not be read.
    #[error("{path}: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        message: String,
    },
    /// A line of the list is malformed.
    #[error("{path}:{line}: {reason}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// No list was found.
    #[error("driver `{name}`: no driver list (set {DRIVERS_ENV}, or run scripts/setup.sh, which writes .cache/drivers/drivers.tsv)")]
    NoList {
        /// The driver asked for.
        name: String,
    },
    /// The list does not have the driver, or setup could not get it.
    #[error("driver `{name}` is not available on this machine: {reason}")]
    Unavailable {
        /// The driver asked for.
        name: String,
        /// Setup's note, or that the list lacks it.
        reason: String,
    },
}

/// One driver of the list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Driver {
    /// Its stable name.
    pub name: String,
    /// Whether setup got it.
    pub available: bool,
    /// Its ICD manifest (for `VK_DRIVER_FILES`).
    pub icd: PathBuf,
    /// A folder of libraries it needs before the system's (for `LD_LIBRARY_PATH`).
    pub library_path: Option<PathBuf>,
    /// Its version as setup found it (`Mesa 25.0.7-2~bpo12+1`).
    pub version: String,
    /// Why it is missing, or empty.
    pub note: String,
}

impl Driver {
    /// The environment that makes a new process load this driver alone: `VK_DRIVER_FILES`
    /// (and the older `VK_ICD_FILENAMES`), `LD_LIBRARY_PATH` with its folder first
    /// (`current` is the present value), and [`SELECTED_ENV`].
    pub fn env(&self, current_library_path: Option<&str>) -> Vec<(String, String)> {
        let icd = self.icd.display().to_string();
        let mut env = vec![
            ("VK_DRIVER_FILES".to_string(), icd.clone()),
            ("VK_ICD_FILENAMES".to_string(), icd),
            (SELECTED_ENV.to_string(), self.name.clone()),
        ];
        if let Some(dir) = &self.library_path {
            let mut value = dir.display().to_string();
            if let Some(rest) = current_library_path.filter(|s| !s.is_empty()) {
                value = format!("{value}:{rest}");
            }
            env.push(("LD_LIBRARY_PATH".to_string(), value));
        }
        env
    }
}

/// The list of drivers.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Drivers {
    /// Where it was read from.
    pub file: PathBuf,
    /// Its drivers, in file order.
    pub drivers: Vec<Driver>,
}

impl Drivers {
    /// Reads the list [`DRIVERS_ENV`] names, or else the first `.cache/drivers/drivers.tsv`
    /// in the current folder or above it, or else above the running executable (a
    /// checkout's `target/release/`); `None` when there is none.
    pub fn locate() -> Result<Option<Drivers>, DriverError> {
        let above = |start: Option<PathBuf>| {
            start.and_then(|dir| {
                dir.ancestors()
                    .map(|d| d.join(".cache/drivers/drivers.tsv"))
                    .find(|f| f.is_file())
            })
        };
        let file = match std::env::var_os(DRIVERS_ENV).filter(|v| !v.is_empty()) {
            Some(dir) => Some(PathBuf::from(dir).join("drivers.tsv")),
            None => {
                above(std::env::current_dir().ok()).or_else(|| above(std::env::current_exe().ok()))
            }
        };
        match file {
            Some(f) if f.is_file() => Self::read(&f).map(Some),
            _ => Ok(None),
        }
    }

    /// Reads and parses `path`.
    pub fn read(path: &Path) -> Result<Drivers, DriverError> {
        let text = std::fs::read_to_string(path).map_err(|e| DriverError::Read {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::parse(path, &text)
    }

    /// Parses the text of a list (`path` names it in errors).
    pub fn parse(path: &Path, text: &str) -> Result<Drivers, DriverError> {
        let fields = ["name", "status", "ICD", "library folder", "version", "note"];
        let mut drivers = Vec::new();
        for (line, f, available) in rows(path, text, &fields)? {
            if available && f[2].is_empty() {
                return Err(DriverError::Parse {
                    path: path.to_path_buf(),
                    line,
                    reason: format!("driver `{}` is ok but has no ICD", f[0]),
                });
            }
            drivers.push(Driver {
                name: f[0].to_string(),
                available,
                icd: PathBuf::from(f[2]),
                library_path: (!f[3].is_empty()).then(|| PathBuf::from(f[3])),
                version: f[4].to_string(),
                note: f[5].to_string(),
            });
        }
        Ok(Drivers {
            file: path.to_path_buf(),
            drivers,
        })
    }

    /// The driver named `name`, if the list has it (available or not).
    pub fn get(&self, name: &str) -> Option<&Driver> {
        self.drivers.iter().find(|d| d.name == name)
    }

    /// The available driver `name`, or why it cannot be had.
    pub fn available(&self, name: &str) -> Result<&Driver, DriverError> {
        match self.get(name) {
            Some(d) if d.available => Ok(d),
            Some(d) => Err(DriverError::Unavailable {
                name: name.into(),
                reason: if d.note.is_empty() {
                    "setup could not get it".into()
                } else {
                    d.note.clone()
                },
            }),
            None => Err(DriverError::Unavailable {
                name: name.into(),
                reason: format!("{} does not list it", self.file.display()),
            }),
        }
    }

    /// The drivers setup got, in file order.
    pub fn usable(&self) -> impl Iterator<Item = &Driver> {
        self.drivers.iter().filter(|d| d.available)
    }
}

/// A validation layer setup made available (`layers.tsv` beside `drivers.tsv`:
/// `name, status, folder for VK_LAYER_PATH, version, note`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layer {
    /// `validation-system` or `validation-chromium`.
    pub name: String,
    /// Whether setup got it.
    pub available: bool,
    /// The folder holding its manifest.
    pub dir: PathBuf,
    /// Its version (`1.4.364`).
    pub version: String,
    /// Why it is missing, or empty.
    pub note: String,
}

impl Layer {
    /// The environment that makes the loader find this layer's manifest first.
    pub fn env(&self) -> Vec<(String, String)> {
        vec![("VK_LAYER_PATH".into(), self.dir.display().to_string())]
    }
}

/// Reads the `layers.tsv` beside `drivers` (none when the file is absent).
pub fn layers(drivers: &Drivers) -> Result<Vec<Layer>, DriverError> {
    let path = drivers.file.with_file_name("layers.tsv");
    if !path.is_file() {
        return Ok(Vec::new());
    }
    let text = std::fs::read_to_string(&path).map_err(|e| DriverError::Read {
        path: path.clone(),
        message: e.to_string(),
    })?;
    let fields = ["name", "status", "folder", "version", "note"];
    let mut layers = Vec::new();
    for (_, f, available) in rows(&path, &text, &fields)? {
        layers.push(Layer {
            name: f[0].into(),
            available,
            dir: PathBuf::from(f[2]),
            version: f[3].into(),
            note: f[4].into(),
        });
    }
    Ok(layers)
}

/// One row of a list: its 1-based line, its fields, and whether its status is `ok`.
type Row<'t> = (usize, Vec<&'t str>, bool);

/// The rows of a tab-separated list whose columns are `fields` (the second a status,
/// `ok` or `missing`): `(1-based line, fields, available)`, skipping blank lines and `#`
/// comments.
fn rows<'t>(path: &Path, text: &'t str, fields: &[&str]) -> Result<Vec<Row<'t>>, DriverError> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() || line.starts_with('#') {
            continue;
        }
        let err = |reason: String| DriverError::Parse {
            path: path.to_path_buf(),
            line: i + 1,
            reason,
        };
        let f: Vec<&str> = line.split('\t').collect();
        if f.len() != fields.len() {
            return Err(err(format!(
                "{} tab-separated fields, expected {} ({})",
                f.len(),
                fields.len(),
                fields.join(", ")
            )));
        }
        let available = match f[1] {
            "ok" => true,
            "missing" => false,
            other => return Err(err(format!("status `{other}`, expected ok or missing"))),
        };
        out.push((i + 1, f, available));
    }
    Ok(out)
}

/// Whether `name` is one of the stable driver names ([`NAMES`]), rather than a part of a
/// device's name.
pub fn is_driver_name(name: &str) -> bool {
    NAMES.contains(&name)
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIST: &str =
        "lavapipe-22\tok\t/usr/share/vulkan/icd.d/lvp_icd.x86_64.json\t\tMesa 22.3.6\t\n\
lavapipe-25\tok\t/c/lavapipe-25/lvp_icd.json\t/c/lavapipe-25/lib\tMesa 25.0.7-2~bpo12+1\t\n\
swiftshader\tmissing\t\t\t\tchromium is not installed\n";

    #[test]
    fn a_list_parses_and_gives_each_driver_its_environment() {
        let d = Drivers::parse(Path::new("drivers.tsv"), LIST).unwrap();
        assert_eq!(d.drivers.len(), 3);
        assert_eq!(d.usable().count(), 2);
        let lvp25 = d.available("lavapipe-25").unwrap();
        assert_eq!(lvp25.version, "Mesa 25.0.7-2~bpo12+1");
        assert_eq!(
            lvp25.env(Some("/opt/x")),
            [
                (
                    "VK_DRIVER_FILES".into(),
                    "/c/lavapipe-25/lvp_icd.json".into()
                ),
                (
                    "VK_ICD_FILENAMES".into(),
                    "/c/lavapipe-25/lvp_icd.json".into()
                ),
                (SELECTED_ENV.into(), "lavapipe-25".into()),
                ("LD_LIBRARY_PATH".into(), "/c/lavapipe-25/lib:/opt/x".into()),
            ]
        );
        // The system driver needs no library folder.
        let lvp22 = d.available("lavapipe-22").unwrap();
        assert_eq!(lvp22.env(None).len(), 3);
        assert_eq!(
            d.available("swiftshader").unwrap_err().to_string(),
            "driver `swiftshader` is not available on this machine: chromium is not installed"
        );
        assert_eq!(
            d.available("radv").unwrap_err().to_string(),
            "driver `radv` is not available on this machine: drivers.tsv does not list it"
        );
        assert!(is_driver_name("swiftshader") && !is_driver_name("llvmpipe"));
    }

    #[test]
    fn a_malformed_line_is_an_error_naming_file_and_line() {
        let bad = "lavapipe-22\tok\t/x.json\t\tMesa\t\nswiftshader\tperhaps\t\t\t\t\n";
        assert_eq!(
            Drivers::parse(Path::new("d.tsv"), bad)
                .unwrap_err()
                .to_string(),
            "d.tsv:2: status `perhaps`, expected ok or missing"
        );
        assert_eq!(
            Drivers::parse(Path::new("d.tsv"), "lavapipe-22\tok\n")
                .unwrap_err()
                .to_string(),
            "d.tsv:1: 2 tab-separated fields, expected 6 (name, status, ICD, library folder, version, note)"
        );
        assert_eq!(
            Drivers::parse(Path::new("d.tsv"), "swiftshader\tok\t\t\t\t\n")
                .unwrap_err()
                .to_string(),
            "d.tsv:1: driver `swiftshader` is ok but has no ICD"
        );
    }
}
