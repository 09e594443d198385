//! The paper's example domains (its Section 8), by name. Each is one of the scene files of
//! `assets/scenes/`, compiled into the crate: the file is the one definition of the domain,
//! its size function, h0, bounding box and fixed points, so `kmg mesh --example NAME`,
//! `kmg mesh assets/scenes/NAME.ron`, the studio and `kmg.example(NAME)` mesh the same scene.

use crate::geometry::Shape;
use crate::mesher::Scene;
use crate::scene_file::{self, SceneFile};

/// One built-in example.
#[derive(Clone, Copy, Debug)]
pub struct Example {
    /// The name used by `kmg mesh --example NAME` (the file `assets/scenes/NAME.ron`).
    pub name: &'static str,
    /// The paper's figures for it.
    pub paper: &'static str,
    /// The scene file's text.
    pub ron: &'static str,
}

impl Example {
    /// The scene file's one-line `description`.
    pub fn description(&self) -> &'static str {
        let key = "description: \"";
        self.ron
            .find(key)
            .map(|i| &self.ron[i + key.len()..])
            .and_then(|rest| rest.find('"').map(|j| &rest[..j]))
            .unwrap_or("")
    }

    /// The scene file, read and checked ([`scene_file::parse`]). The files are checked by the
    /// crate's tests, so this is `Some` for every entry of [`EXAMPLES`].
    pub fn file(&self) -> Option<SceneFile> {
        scene_file::parse(self.ron).ok()
    }
}

macro_rules! example {
    ($name:literal, $paper:literal) => {
        Example {
            name: $name,
            paper: $paper,
            ron: include_str!(concat!("../../../assets/scenes/", $name, ".ron")),
        }
    };
}

/// Every built-in example.
pub const EXAMPLES: &[Example] = &[
    example!("disc", "N = 364, q_min 0.51"),
    example!("disc-graded", "N = 580-613, q_min 0.56-0.78"),
    example!("lshape", "N = 129, q_min 0.71"),
    example!("polygon", "Persson-Strang q_min 0.26"),
    example!("hook", "N = 1520, q_min 0.71"),
    example!("holes", "N = 1184, q_min 0.60"),
    example!("cavity", "N = 2629, q_min 0.64"),
    example!("two-circles", "(original test script)"),
];

/// The example called `name`, if any.
pub fn find(name: &str) -> Option<&'static Example> {
    EXAMPLES.iter().find(|e| e.name == name)
}

/// The scene file of a named example; `None` for an unknown name.
pub fn file(name: &str) -> Option<SceneFile> {
    find(name)?.file()
}

/// The geometry tree of a named example.
pub fn shape(name: &str) -> Option<Shape> {
    Some(file(name)?.geometry)
}

/// The scene of a named example, as in the paper; `None` for an unknown name.
pub fn scene(name: &str) -> Option<Scene> {
    file(name)?.to_scene().ok()
}

impl SceneFile {
    /// The file of a built-in example (the bundled `assets/scenes/NAME.ron`); `None` for an
    /// unknown name. Defined here, so that `scene_file` does not depend on the examples.
    pub fn from_example(name: &str) -> Option<Self> {
        file(name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_example_file_reads_and_has_its_description() {
        for ex in EXAMPLES {
            let f = ex
                .file()
                .unwrap_or_else(|| panic!("{} does not read", ex.name));
            assert!(!ex.description().is_empty(), "{}", ex.name);
            assert_eq!(f.description, ex.description(), "{}", ex.name);
            assert!(scene(ex.name).is_some(), "{}", ex.name);
        }
        assert!(find("no-such-example").is_none());
        assert!(scene("no-such-example").is_none());
    }
}
