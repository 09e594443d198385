//! The command line of `kmg-studio`: `[--example NAME | --scene FILE] [--distance EXPR] [--h0 X]
//! [--seed N] [--medial-axis] [--steps N | --run] [--refine LEVELS] [--screenshot PATH]
//! [--pan-zoom FRAMES] [--report] [--file-dialog] [--no-vsync]`.

use std::fmt;
use std::path::PathBuf;

use kmg_core::examples;

/// How many steps a scripted start performs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScriptSteps {
    /// No steps: the Step-0 nodes.
    None,
    /// Exactly this many iterations (fewer if the run ends first).
    Count(usize),
    /// Until the run converges or reaches the iteration limit.
    ToEnd,
}

/// What a scripted start does after opening the window.
#[derive(Clone, Debug, PartialEq)]
pub struct Script {
    /// The steps to perform.
    pub steps: ScriptSteps,
    /// Where to save a PNG of the window, if anywhere.
    pub screenshot: Option<PathBuf>,
    /// Refinement levels applied after the steps (0: none).
    pub refine: usize,
    /// Frames of scripted pan and zoom after the steps (for measuring the frame rate).
    pub pan_zoom_frames: usize,
    /// Print frame-rate and upload figures to stdout at the end.
    pub report: bool,
    /// Open the in-app file dialog (Save scene as) before the screenshot.
    pub file_dialog: bool,
}

/// Everything the command line chose.
#[derive(Clone, Debug, PartialEq)]
pub struct AppConfig {
    /// The example to open.
    pub example: String,
    /// An h0 other than the paper's.
    pub h0: Option<f64>,
    /// A seed other than the paper's 0.
    pub seed: Option<u64>,
    /// Start with the medial-axis overlay on.
    pub medial_axis: bool,
    /// Present without waiting for vertical sync (for measuring frame rates).
    pub no_vsync: bool,
    /// A scripted start: do the steps, take the screenshot and close.
    pub script: Option<Script>,
    /// A scene file to open instead of the example (`--scene FILE`).
    pub scene: Option<PathBuf>,
    /// A typed distance function applied at the start, as if typed into the d(x, y) field
    /// (`--distance EXPR`).
    pub distance: Option<String>,
    /// Open the scene of the last session (eframe persistence) when no example, scene or
    /// script was given on the command line.
    pub restore: bool,
}

impl Default for AppConfig {
    fn default() -> Self {
        Self {
            example: "hook".to_owned(),
            h0: None,
            seed: None,
            medial_axis: false,
            no_vsync: false,
            script: None,
            scene: None,
            distance: None,
            restore: false,
        }
    }
}

/// A mistake on the command line.
#[derive(Clone, Debug, PartialEq)]
pub enum ArgsError {
    /// `--help` was given: print the usage.
    Help,
    /// An option that does not exist.
    Unknown(String),
    /// An option without its value.
    MissingValue(&'static str),
    /// A value that does not parse or is out of range.
    BadValue {
        /// The option.
        option: &'static str,
        /// What was given.
        value: String,
        /// What is expected.
        expected: &'static str,
    },
    /// An example name that is not one of the paper's.
    UnknownExample(String),
    /// `--steps` and `--run` together.
    StepsAndRun,
}

/// The usage text.
pub const USAGE: &str = "usage: kmg-studio [--example NAME] [--h0 X] [--seed N] [--medial-axis] \
[--scene FILE] [--distance EXPR] [--steps N | --run] [--refine LEVELS] [--screenshot PATH] \
[--pan-zoom FRAMES] [--report] [--file-dialog] [--no-vsync]";

impl fmt::Display for ArgsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ArgsError::Help => write!(f, "{USAGE}"),
            ArgsError::Unknown(a) => write!(f, "unknown option {a:?}\n{USAGE}"),
            ArgsError::MissingValue(o) => write!(f, "{o} needs a value\n{USAGE}"),
            ArgsError::BadValue {
                option,
                value,
                expected,
            } => write!(f, "{option} {value:?}: expected {expected}"),
            ArgsError::UnknownExample(n) => {
                let names: Vec<&str> = examples::EXAMPLES.iter().map(|e| e.name).collect();
                write!(
                    f,
                    "unknown example {n:?}; the examples are: {}",
                    names.join(", ")
                )
            }
            ArgsError::StepsAndRun => write!(f, "--steps and --run exclude each other"),
        }
    }
}

impl std::error::Error for ArgsError {}

/// Parses the arguments (without the program name).
pub fn parse<I: IntoIterator<Item = String>>(args: I) -> Result<AppConfig, ArgsError> {
    let mut config = AppConfig::default();
    let mut steps = ScriptSteps::None;
    let mut screenshot = None;
    let mut pan_zoom_frames = 0;
    let mut refine = 0;
    let mut report = false;
    let mut file_dialog = false;
    let mut scripted = false;
    let mut chosen = false;
    let mut it = args.into_iter();
    while let Some(arg) = it.next() {
        let mut value = |option: &'static str| it.next().ok_or(ArgsError::MissingValue(option));
        match arg.as_str() {
            "-h" | "--help" => return Err(ArgsError::Help),
            "--example" => {
                let name = value("--example")?;
                if examples::scene(&name).is_none() {
                    return Err(ArgsError::UnknownExample(name));
                }
                config.example = name;
                chosen = true;
            }
            "--scene" => {
                config.scene = Some(PathBuf::from(value("--scene")?));
                chosen = true;
            }
            "--h0" => {
                let v = value("--h0")?;
                match v.parse::<f64>() {
                    Ok(h) if h.is_finite() && h > 0.0 => config.h0 = Some(h),
                    _ => {
                        return Err(ArgsError::BadValue {
                            option: "--h0",
                            value: v,
                            expected: "a positive number",
                        });
                    }
                }
            }
            "--seed" => {
                let v = value("--seed")?;
                let Ok(seed) = v.parse::<u64>() else {
                    return Err(ArgsError::BadValue {
                        option: "--seed",
                        value: v,
                        expected: "a whole number",
                    });
                };
                config.seed = Some(seed);
            }
            "--medial-axis" => config.medial_axis = true,
            "--no-vsync" => config.no_vsync = true,
            "--steps" => {
                let v = value("--steps")?;
                if steps == ScriptSteps::ToEnd {
                    return Err(ArgsError::StepsAndRun);
                }
                let Ok(n) = v.parse::<usize>() else {
                    return Err(ArgsError::BadValue {
                        option: "--steps",
                        value: v,
                        expected: "a whole number",
                    });
                };
                steps = ScriptSteps::Count(n);
                scripted = true;
            }
            "--run" => {
                if matches!(steps, ScriptSteps::Count(_)) {
                    return Err(ArgsError::StepsAndRun);
                }
                steps = ScriptSteps::ToEnd;
                scripted = true;
            }
            "--screenshot" => {
                screenshot = Some(PathBuf::from(value("--screenshot")?));
                scripted = true;
            }
            "--pan-zoom" => {
                let v = value("--pan-zoom")?;
                let Ok(n) = v.parse::<usize>() else {
                    return Err(ArgsError::BadValue {
                        option: "--pan-zoom",
                        value: v,
                        expected: "a whole number of frames",
                    });
                };
                pan_zoom_frames = n;
                scripted = true;
            }
            "--refine" => {
                let v = value("--refine")?;
                match v.parse::<usize>() {
                    Ok(n) if n <= 10 => refine = n,
                    _ => {
                        return Err(ArgsError::BadValue {
                            option: "--refine",
                            value: v,
                            expected: "a number of levels from 0 to 10",
                        });
                    }
                }
                scripted = true;
            }
            "--report" => {
                report = true;
                scripted = true;
            }
            "--distance" => {
                config.distance = Some(value("--distance")?);
                chosen = true;
            }
            "--file-dialog" => {
                file_dialog = true;
                scripted = true;
            }
            other => return Err(ArgsError::Unknown(other.to_owned())),
        }
    }
    if scripted {
        config.script = Some(Script {
            steps,
            screenshot,
            refine,
            pan_zoom_frames,
            report,
            file_dialog,
        });
    }
    config.restore = !chosen && config.script.is_none();
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(a: &[&str]) -> Result<AppConfig, ArgsError> {
        parse(a.iter().map(|s| (*s).to_owned()))
    }

    #[test]
    fn scripted_start() {
        let c = p(&[
            "--example",
            "lshape",
            "--steps",
            "40",
            "--screenshot",
            "a.png",
        ])
        .unwrap();
        assert_eq!(c.example, "lshape");
        let s = c.script.unwrap();
        assert_eq!(s.steps, ScriptSteps::Count(40));
        assert_eq!(s.screenshot, Some(PathBuf::from("a.png")));
        let c = p(&["--distance", "x^2 + y^2 - 1", "--file-dialog"]).unwrap();
        assert_eq!(c.distance.as_deref(), Some("x^2 + y^2 - 1"));
        assert!(c.script.unwrap().file_dialog);
        assert!(!c.restore);
        assert_eq!(
            p(&["--distance"]),
            Err(ArgsError::MissingValue("--distance"))
        );
        let c = p(&["--run", "--h0", "0.02"]).unwrap();
        assert_eq!(c.h0, Some(0.02));
        assert_eq!(c.script.unwrap().steps, ScriptSteps::ToEnd);
        // Nothing given: the defaults, and the last session's scene is restored.
        assert_eq!(
            p(&[]).unwrap(),
            AppConfig {
                restore: true,
                ..AppConfig::default()
            }
        );
        assert!(!p(&["--example", "disc"]).unwrap().restore);
        let c = p(&["--scene", "s.ron"]).unwrap();
        assert_eq!(c.scene, Some(PathBuf::from("s.ron")));
        assert!(!c.restore);
    }

    #[test]
    fn mistakes_are_errors_not_panics() {
        assert_eq!(p(&["--steps"]), Err(ArgsError::MissingValue("--steps")));
        assert!(matches!(
            p(&["--steps", "x"]),
            Err(ArgsError::BadValue { .. })
        ));
        assert!(matches!(
            p(&["--h0", "-1"]),
            Err(ArgsError::BadValue { .. })
        ));
        assert!(matches!(
            p(&["--h0", "nan"]),
            Err(ArgsError::BadValue { .. })
        ));
        assert_eq!(p(&["--run", "--steps", "3"]), Err(ArgsError::StepsAndRun));
        assert!(matches!(
            p(&["--example", "moon"]),
            Err(ArgsError::UnknownExample(_))
        ));
        assert!(matches!(p(&["--frobnicate"]), Err(ArgsError::Unknown(_))));
        assert!(
            p(&["--example", "moon"])
                .unwrap_err()
                .to_string()
                .contains("hook")
        );
    }
}
