//! The paper's example domains (Section 8, DESIGN.md), by name, with their size functions,
//! h0, bounding boxes and fixed points.

use glam::DVec2;

use crate::bbox::BBox;
use crate::geometry::Shape;
use crate::mesher::Scene;
use crate::size::SizeFunction;

/// One built-in example.
#[derive(Clone, Copy, Debug)]
pub struct Example {
    /// The name used by `kmg mesh --example NAME`.
    pub name: &'static str,
    /// One line about it.
    pub description: &'static str,
    /// The paper's figures for it.
    pub paper: &'static str,
}

/// Every built-in example.
pub const EXAMPLES: &[Example] = &[
    Example {
        name: "disc",
        description: "unit disc, uniform size h = 1, h0 = 0.1 (Table 5)",
        paper: "N = 364, q_min 0.51",
    },
    Example {
        name: "disc-graded",
        description: "unit disc, h = 1 + r, h0 = 0.05 (Table 6)",
        paper: "N = 580-613, q_min 0.56-0.78",
    },
    Example {
        name: "lshape",
        description: "L-shaped polygon, h = 1 + 5r, h0 = 0.05 (Table 8)",
        paper: "N = 129, q_min 0.71",
    },
    Example {
        name: "polygon",
        description: "distmesh's polygon, h = 1 + |min(0, y)|^2 / 2, h0 = 0.055 (Figure 4)",
        paper: "Persson-Strang q_min 0.26",
    },
    Example {
        name: "hook",
        description: "hook form, geometry-based size, alpha = 0.4, h0 = 0.0125 (Figure 8)",
        paper: "N = 1520, q_min 0.71",
    },
    Example {
        name: "holes",
        description: "square with four holes, geometry-based size, alpha = 0.4, h0 = 0.025 (Figure 10)",
        paper: "N = 1184, q_min 0.60",
    },
    Example {
        name: "cavity",
        description: "cavity polygon, geometry-based size, alpha = 0.4, h0 = 0.0125 (Figure 11)",
        paper: "N = 2629, q_min 0.64",
    },
    Example {
        name: "two-circles",
        description: "unit disc minus a disc of radius 0.5 at (-0.4, 0), geometry-based size, h0 = 0.035",
        paper: "(original test script)",
    },
];

/// The L-shape polygon of Figures 3 and 7.
pub const LSHAPE: [[f64; 2]; 6] = [
    [-1.0, -1.0],
    [0.0, -2.0],
    [2.0, 0.0],
    [0.0, 2.0],
    [-1.0, 1.0],
    [0.0, 0.0],
];

/// distmesh's polygon (Figure 4).
pub const POLYGON: [[f64; 2]; 10] = [
    [-0.4, -0.5],
    [0.4, -0.2],
    [0.4, -0.7],
    [1.5, -0.4],
    [0.9, 0.1],
    [1.6, 0.8],
    [0.5, 0.5],
    [0.2, 1.0],
    [0.1, 0.4],
    [-0.7, 0.7],
];

const DISC_FIXED: [[f64; 2]; 5] = [[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0], [0.0, 0.0]];

/// The geometry tree of a named example.
pub fn shape(name: &str) -> Option<Shape> {
    Some(match name {
        "disc" | "disc-graded" => Shape::circle([0.0, 0.0], 1.0).named("circle"),
        "lshape" => Shape::polygon(&LSHAPE).named("lshape"),
        "polygon" => Shape::polygon(&POLYGON).named("polygon"),
        "hook" => Shape::Intersection(vec![
            Shape::circle([0.0, 0.0], 1.0).named("outer"),
            Shape::HalfPlane {
                point: [0.0, 0.0],
                normal: [0.0, -1.0],
            }
            .named("bottom"),
        ])
        .minus(Shape::circle([-0.4, 0.0], 0.55).named("inner")),
        "holes" => Shape::rectangle(-1.0, 1.0, -1.0, 1.0)
            .named("outer")
            .minus(Shape::Union(vec![
                Shape::circle([-0.5, -0.5], 0.25).named("hole1"),
                Shape::circle([0.5, -0.5], 0.25).named("hole2"),
                Shape::circle([0.5, 0.5], 0.25).named("hole3"),
                Shape::circle([-0.5, 0.5], 0.25).named("hole4"),
            ])),
        "cavity" => Shape::Union(vec![
            Shape::rectangle(0.0, 1.0, -1.0, 0.0).named("cavity"),
            Shape::rectangle(-0.25, 1.25, 0.0, 0.25).named("channel"),
        ]),
        "two-circles" => Shape::circle([0.0, 0.0], 1.0)
            .named("outer")
            .minus(Shape::circle([-0.4, 0.0], 0.5).named("inner")),
        _ => return None,
    })
}

/// The scene of a named example, as in the paper; `None` for an unknown name.
pub fn scene(name: &str) -> Option<Scene> {
    let g = shape(name)?;
    let bb = |a: [f64; 2], b: [f64; 2]| BBox::new(a, b);
    let geometric = SizeFunction::Geometric { alpha: 0.4 };
    Some(match name {
        "disc" => Scene::new(g, 0.1, bb([-1.0, -1.0], [1.0, 1.0])).with_fixed(&DISC_FIXED),
        "disc-graded" => Scene::new(g, 0.05, bb([-1.0, -1.0], [1.0, 1.0]))
            .with_fixed(&DISC_FIXED)
            .with_size(SizeFunction::from_fn(|p: DVec2| 1.0 + p.length())),
        "lshape" => Scene::new(g, 0.05, bb([-1.0, -2.0], [2.0, 2.0]))
            .with_fixed(&LSHAPE)
            .with_size(SizeFunction::from_fn(|p: DVec2| 1.0 + 5.0 * p.length())),
        "polygon" => Scene::new(g, 0.055, bb([-1.0, -1.0], [2.0, 1.0]))
            .with_fixed(&POLYGON)
            .with_size(SizeFunction::from_fn(|p: DVec2| {
                1.0 + 0.5 * p.y.min(0.0).powi(2)
            })),
        "hook" => Scene::new(g, 0.0125, bb([-1.0, 0.0], [1.0, 1.0]))
            .with_fixed(&[[-1.0, 0.0], [0.0, 1.0], [-0.95, 0.0], [0.15, 0.0]])
            .with_size(geometric),
        "holes" => Scene::new(g, 0.025, bb([-1.0, -1.0], [1.0, 1.0]))
            .with_fixed(&[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
            .with_size(geometric),
        "cavity" => Scene::new(g, 0.0125, bb([-0.25, -1.0], [1.25, 0.25]))
            .with_fixed(&[
                [-0.25, 0.0],
                [0.0, 0.0],
                [0.0, -1.0],
                [1.0, -1.0],
                [1.0, 0.0],
                [1.25, 0.0],
                [1.25, 0.25],
                [-0.25, 0.25],
            ])
            .with_size(geometric),
        "two-circles" => Scene::new(g, 0.035, bb([-1.0, -1.0], [1.0, 1.0]))
            .with_fixed(&[[-1.0, 0.0], [1.0, 0.0], [0.1, 0.0]])
            .with_size(geometric),
        _ => return None,
    })
}
