//! The drawing model: labelled primitives (rectangle, square, circle, ellipse, polygon, each
//! optionally rotated) combined by a set formula as in MATLAB's pdetool, with boundary names
//! and a local size per primitive. A [`Drawing`] is data, saved inside a scene file
//! ([`crate::SceneFile::drawing`]); it becomes the [`Shape`] tree ([`Drawing::to_shape`]),
//! a geometry whose boundary tags carry the names ([`Drawing::geometry`]), its corners
//! ([`corners::find`]), its bounding box ([`Drawing::bbox`]) and its size field
//! ([`crate::size::LocalSizes`]).
//!
//! ```
//! use kmg_core::drawing::{Drawing, Primitive, PrimitiveShape};
//! let mut d = Drawing::new(vec![
//!     Primitive::new("R1", PrimitiveShape::Rectangle { min: [-1.0, -1.0], max: [1.0, 1.0] }),
//!     Primitive::new("C1", PrimitiveShape::Circle { center: [0.0, 0.0], radius: 0.5 }),
//! ]);
//! d.formula = "R1 - C1".into();
//! let shape = d.to_shape().unwrap();
//! use kmg_core::Distance;
//! assert!(shape.distance(kmg_core::DVec2::new(0.75, 0.0)) < 0.0);
//! assert!(shape.distance(kmg_core::DVec2::new(0.0, 0.0)) > 0.0);
//! ```

pub mod corners;
pub mod formula;

use std::collections::BTreeMap;

use glam::DVec2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::bbox::BBox;
use crate::distance::Distance;
use crate::geometry::Shape;
use crate::geometry::walk::Place;
pub use formula::{Formula, FormulaError};

/// One drawn object: its label (`R1`, `SQ1`, `C1`, `E1`, `P1` as pdetool names them), its
/// shape, a rotation, a local size and the names of its boundary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Primitive {
    /// The label the formula uses: a letter or `_`, then letters, digits or `_`; unique.
    pub label: String,
    /// The shape before rotation.
    pub shape: PrimitiveShape,
    /// Counter-clockwise rotation in radians about the shape's centre
    /// ([`PrimitiveShape::center`]).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub angle: f64,
    /// The local size: the edge length wanted on this primitive's boundary (in the units of
    /// the coordinates, like h0), growing away from it by [`Drawing::grade`]
    /// ([`crate::size::LocalSizes`]); `None` leaves the size function alone.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "crate::drawing::bare_option"
    )]
    pub h: Option<f64>,
    /// A name for the whole boundary of this primitive (empty: named after the label).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub name: String,
    /// Names of single sides, by index: a rectangle's or square's 0 bottom, 1 right, 2 top,
    /// 3 left (before rotation); a polygon's side `i` runs from vertex `i` to vertex `i + 1`.
    /// A side's name takes precedence over [`Primitive::name`].
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub sides: BTreeMap<u32, String>,
    /// A polygon's original pieces (an imported outline: an SVG segment, a DXF entity,
    /// flattened to several sides): the first side of each, ascending; the sides from one
    /// to the next make the piece (the last runs round to the first). Empty: each side is a
    /// piece of its own.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pieces: Vec<u32>,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// The shape of a primitive, unrotated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum PrimitiveShape {
    /// The rectangle `[min.x, max.x] × [min.y, max.y]`.
    Rectangle {
        /// Lower-left corner.
        min: [f64; 2],
        /// Upper-right corner.
        max: [f64; 2],
    },
    /// The square with lower-left corner `min` and side `side`.
    Square {
        /// Lower-left corner.
        min: [f64; 2],
        /// Side length, > 0.
        side: f64,
    },
    /// The disc of centre `center` and radius `radius`.
    Circle {
        /// Centre.
        center: [f64; 2],
        /// Radius, > 0.
        radius: f64,
    },
    /// The ellipse of centre `center` and semi-axes `radii` (along x and y before rotation).
    Ellipse {
        /// Centre.
        center: [f64; 2],
        /// Semi-axes, both > 0.
        radii: [f64; 2],
    },
    /// A simple polygon (at least three vertices, not crossing itself).
    Polygon {
        /// The vertices in order; the last joins the first.
        vertices: Vec<[f64; 2]>,
    },
}

impl PrimitiveShape {
    /// The label prefix pdetool uses for this kind: `R`, `SQ`, `C`, `E` or `P`.
    pub fn prefix(&self) -> &'static str {
        match self {
            PrimitiveShape::Rectangle { .. } => "R",
            PrimitiveShape::Square { .. } => "SQ",
            PrimitiveShape::Circle { .. } => "C",
            PrimitiveShape::Ellipse { .. } => "E",
            PrimitiveShape::Polygon { .. } => "P",
        }
    }

    /// The centre of rotation: the centre of a rectangle, square, circle or ellipse, the mean
    /// of a polygon's vertices.
    pub fn center(&self) -> [f64; 2] {
        match self {
            PrimitiveShape::Rectangle { min, max } => {
                [(min[0] + max[0]) / 2.0, (min[1] + max[1]) / 2.0]
            }
            PrimitiveShape::Square { min, side } => [min[0] + side / 2.0, min[1] + side / 2.0],
            PrimitiveShape::Circle { center, .. } | PrimitiveShape::Ellipse { center, .. } => {
                *center
            }
            PrimitiveShape::Polygon { vertices } => {
                let n = vertices.len().max(1) as f64;
                let s = vertices
                    .iter()
                    .fold([0.0, 0.0], |a, v| [a[0] + v[0], a[1] + v[1]]);
                [s[0] / n, s[1] / n]
            }
        }
    }

    /// The number of boundary sides that can be named one by one (0 for curves).
    pub fn side_count(&self) -> usize {
        match self {
            PrimitiveShape::Rectangle { .. } | PrimitiveShape::Square { .. } => 4,
            PrimitiveShape::Circle { .. } | PrimitiveShape::Ellipse { .. } => 0,
            PrimitiveShape::Polygon { vertices } => vertices.len(),
        }
    }

    /// The unrotated primitive as a [`Shape`] leaf.
    fn leaf(&self) -> Shape {
        match self {
            PrimitiveShape::Rectangle { min, max } => Shape::Rectangle {
                min: *min,
                max: *max,
            },
            PrimitiveShape::Square { min, side } => Shape::Rectangle {
                min: *min,
                max: [min[0] + side, min[1] + side],
            },
            PrimitiveShape::Circle { center, radius } => Shape::Circle {
                center: *center,
                radius: *radius,
            },
            PrimitiveShape::Ellipse { center, radii } => Shape::Ellipse {
                center: *center,
                radii: *radii,
            },
            PrimitiveShape::Polygon { vertices } => Shape::Polygon {
                vertices: vertices.clone(),
            },
        }
    }
}

const RECT_SIDES: [&str; 4] = ["bottom", "right", "top", "left"];

impl Primitive {
    /// A primitive with no rotation, local size or names.
    pub fn new(label: &str, shape: PrimitiveShape) -> Self {
        Self {
            label: label.to_owned(),
            shape,
            angle: 0.0,
            h: None,
            name: String::new(),
            sides: BTreeMap::new(),
            pieces: Vec::new(),
        }
    }

    /// Sets the rotation (radians, about [`PrimitiveShape::center`]).
    pub fn rotated(mut self, angle: f64) -> Self {
        self.angle = angle;
        self
    }

    /// Sets the local size.
    pub fn with_h(mut self, h: f64) -> Self {
        self.h = Some(h);
        self
    }

    /// Names the whole boundary.
    pub fn named(mut self, name: &str) -> Self {
        self.name = name.to_owned();
        self
    }

    /// Names side `side` (see [`Primitive::sides`]).
    pub fn with_side_name(mut self, side: u32, name: &str) -> Self {
        self.sides.insert(side, name.to_owned());
        self
    }

    /// The primitive as a [`Shape`]: the leaf, rotated when `angle != 0`, named by its label.
    pub fn to_shape(&self) -> Shape {
        let leaf = self.shape.leaf();
        let placed = if self.angle == 0.0 {
            leaf
        } else {
            Shape::Rotate {
                angle: self.angle,
                center: self.shape.center(),
                shape: Box::new(leaf),
            }
        };
        placed.named(&self.label)
    }

    /// The boundary name of each leaf of [`Primitive::to_shape`], in the tree's leaf order.
    pub fn leaf_names(&self) -> Vec<String> {
        self.leaf_names_given()
            .into_iter()
            .map(|(n, _)| n)
            .collect()
    }

    /// [`Primitive::leaf_names`], each with whether the user gave it ([`Primitive::name`],
    /// [`Primitive::sides`]) rather than it being made up from the label.
    pub fn leaf_names_given(&self) -> Vec<(String, bool)> {
        let whole = |default: String| {
            if self.name.is_empty() {
                (default, false)
            } else {
                (self.name.clone(), true)
            }
        };
        let side = |i: usize, default: String| {
            self.sides
                .get(&(i as u32))
                .map(|n| (n.clone(), true))
                .unwrap_or_else(|| whole(default))
        };
        match &self.shape {
            PrimitiveShape::Circle { .. } | PrimitiveShape::Ellipse { .. } => {
                vec![whole(self.label.clone())]
            }
            PrimitiveShape::Rectangle { .. } | PrimitiveShape::Square { .. } => RECT_SIDES
                .iter()
                .enumerate()
                .map(|(i, s)| side(i, format!("{}.{s}", self.label)))
                .collect(),
            // A polygon is named as a whole, as a circle is (an imported outline has many
            // sides); its sides can be named one by one.
            PrimitiveShape::Polygon { vertices } => (0..vertices.len())
                .map(|i| side(i, self.label.clone()))
                .collect(),
        }
    }

    /// The sides of the piece side `side` belongs to (see [`Primitive::pieces`]): `side`
    /// alone when no pieces are known.
    pub fn piece_sides(&self, side: u32) -> Vec<u32> {
        let n = self.shape.side_count() as u32;
        let starts: Vec<u32> = self.pieces.iter().copied().filter(|&s| s < n).collect();
        if starts.is_empty() || side >= n {
            return vec![side];
        }
        let k = starts
            .iter()
            .rposition(|&s| s <= side)
            .unwrap_or(starts.len() - 1);
        let (first, next) = (starts[k], starts[(k + 1) % starts.len()]);
        let len = if next > first {
            next - first
        } else {
            n - first + next
        };
        (0..len).map(|j| (first + j) % n).collect()
    }

    /// The corners of the rotated primitive (rectangles, squares, polygons), in world
    /// coordinates.
    pub fn vertices(&self) -> Vec<DVec2> {
        let raw: Vec<[f64; 2]> = match &self.shape {
            PrimitiveShape::Rectangle { min, max } => {
                vec![*min, [max[0], min[1]], *max, [min[0], max[1]]]
            }
            PrimitiveShape::Square { min, side } => vec![
                *min,
                [min[0] + side, min[1]],
                [min[0] + side, min[1] + side],
                [min[0], min[1] + side],
            ],
            PrimitiveShape::Polygon { vertices } => vertices.clone(),
            _ => Vec::new(),
        };
        let turned = Place::Rotate {
            angle: self.angle,
            center: DVec2::from(self.shape.center()),
        };
        raw.into_iter()
            .map(|v| {
                let p = DVec2::from(v);
                if self.angle == 0.0 {
                    p
                } else {
                    turned.point_out(p)
                }
            })
            .collect()
    }

    /// The axis-aligned box of the rotated primitive (exact).
    pub fn bbox(&self) -> BBox {
        let c = DVec2::from(self.shape.center());
        let half = match &self.shape {
            PrimitiveShape::Circle { radius, .. } => Some(DVec2::splat(*radius)),
            PrimitiveShape::Ellipse { radii, .. } => {
                let (s, co) = self.angle.sin_cos();
                let (a, b) = (radii[0], radii[1]);
                Some(DVec2::new(
                    (a * a * co * co + b * b * s * s).sqrt(),
                    (a * a * s * s + b * b * co * co).sqrt(),
                ))
            }
            _ => None,
        };
        if let Some(h) = half {
            return BBox::new((c - h).into(), (c + h).into());
        }
        let vs = self.vertices();
        let lo = vs.iter().fold(DVec2::INFINITY, |a, &v| a.min(v));
        let hi = vs.iter().fold(DVec2::NEG_INFINITY, |a, &v| a.max(v));
        BBox::new(lo.into(), hi.into())
    }
}

/// Why a drawing cannot be turned into a domain.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum DrawingError {
    /// The set formula is wrong at a column.
    #[error("formula {formula:?}, {error}")]
    Formula {
        /// The formula.
        formula: String,
        /// The mistake and its column.
        error: FormulaError,
    },
    /// A primitive is invalid; `label` names it (or is empty for a drawing-wide problem).
    #[error("{}{message}", if label.is_empty() { String::new() } else { format!("primitive {label}: ") })]
    Primitive {
        /// The primitive's label.
        label: String,
        /// What is wrong.
        message: String,
    },
}

fn default_grade() -> f64 {
    0.3
}

fn is_default_grade(g: &f64) -> bool {
    *g == default_grade()
}

/// A drawing: primitives and the set formula that combines them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Drawing {
    /// The primitives, in drawing order.
    pub primitives: Vec<Primitive>,
    /// The set formula (`R1 + C1 - C2`, see [`formula`]); empty: the union of all primitives.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub formula: String,
    /// How fast a local size grows away from its primitive: the edge length grows by `grade`
    /// times the distance (0.3 unless given).
    #[serde(default = "default_grade", skip_serializing_if = "is_default_grade")]
    pub grade: f64,
    /// Regions (materials), each a set formula over the labels ([`crate::regions`]), in
    /// order: a region is its formula within the domain minus the regions before it.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub regions: Vec<crate::regions::RegionSpec>,
    /// The name of what the regions leave (`"domain"` when left out).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "crate::drawing::bare_option"
    )]
    pub background: Option<String>,
}

fn valid_label(l: &str) -> bool {
    let mut c = l.chars();
    c.next()
        .is_some_and(|f| f.is_ascii_alphabetic() || f == '_')
        && c.all(|x| x.is_ascii_alphanumeric() || x == '_')
}

impl Drawing {
    /// A drawing of these primitives with the default formula (their union).
    pub fn new(primitives: Vec<Primitive>) -> Self {
        Self {
            primitives,
            formula: String::new(),
            grade: default_grade(),
            regions: Vec::new(),
            background: None,
        }
    }

    /// The shape of a region's set formula over the labels: each primitive named by its
    /// [`Primitive::name`] (the interface's name), unnamed where it has none.
    pub fn region_shape(&self, text: &str) -> Result<Shape, DrawingError> {
        let f = formula::parse(text, &self.labels()).map_err(|error| DrawingError::Formula {
            formula: text.to_owned(),
            error,
        })?;
        Ok(self.region_shape_of(&f))
    }

    fn region_shape_of(&self, f: &Formula) -> Shape {
        match f {
            Formula::Label(l) => self.primitive(l).map_or_else(
                || Shape::Union(Vec::new()),
                |p| {
                    let bare = match p.to_shape() {
                        Shape::Named { shape, .. } => *shape,
                        other => other,
                    };
                    if p.name.is_empty() {
                        bare
                    } else {
                        bare.named(&p.name)
                    }
                },
            ),
            Formula::Union(v) => Shape::Union(v.iter().map(|x| self.region_shape_of(x)).collect()),
            Formula::Intersection(v) => {
                Shape::Intersection(v.iter().map(|x| self.region_shape_of(x)).collect())
            }
            Formula::Difference(a, b) => Shape::Difference(
                Box::new(self.region_shape_of(a)),
                Box::new(self.region_shape_of(b)),
            ),
        }
    }

    /// The first free label for a new primitive of this kind (`R1`, `R2`, ... as pdetool).
    pub fn next_label(&self, shape: &PrimitiveShape) -> String {
        let prefix = shape.prefix();
        (1..)
            .map(|i| format!("{prefix}{i}"))
            .find(|l| self.primitive(l).is_none())
            .unwrap_or_default()
    }

    /// The primitive labelled `label`.
    pub fn primitive(&self, label: &str) -> Option<&Primitive> {
        self.primitives.iter().find(|p| p.label == label)
    }

    /// The labels, in drawing order.
    pub fn labels(&self) -> Vec<&str> {
        self.primitives.iter().map(|p| p.label.as_str()).collect()
    }

    /// The parsed formula: [`Drawing::formula`], or the union of all primitives when it is
    /// blank (the primitive itself when there is one).
    pub fn parsed_formula(&self) -> Result<Formula, DrawingError> {
        let labels = self.labels();
        if self.formula.trim().is_empty() {
            if labels.is_empty() {
                return Err(DrawingError::Primitive {
                    label: String::new(),
                    message: "the drawing has no primitives".into(),
                });
            }
            let mut all: Vec<Formula> = labels
                .iter()
                .map(|l| Formula::Label((*l).to_owned()))
                .collect();
            return Ok(if all.len() == 1 {
                all.remove(0)
            } else {
                Formula::Union(all)
            });
        }
        formula::parse(&self.formula, &labels).map_err(|error| DrawingError::Formula {
            formula: self.formula.clone(),
            error,
        })
    }

    /// Checks every primitive (label, parameters, rotation, local size, names) and the
    /// formula.
    pub fn check(&self) -> Result<(), DrawingError> {
        let bad = |label: &str, message: String| DrawingError::Primitive {
            label: label.to_owned(),
            message,
        };
        for (i, p) in self.primitives.iter().enumerate() {
            let l = p.label.as_str();
            if !valid_label(l) {
                return Err(bad(
                    l,
                    format!(
                        "primitive {i} has the label {l:?}; a label is a letter or '_' followed by letters, digits or '_'"
                    ),
                ));
            }
            if self.primitives[..i].iter().any(|q| q.label == p.label) {
                return Err(bad(l, "the label is used twice".into()));
            }
            if let PrimitiveShape::Square { side, .. } = p.shape
                && !(side.is_finite() && side > 0.0)
            {
                return Err(bad(
                    l,
                    format!("a square's side must be positive, got {side}"),
                ));
            }
            if let Err(crate::GeometryError::Invalid { what, .. }) = p.shape.leaf().check() {
                return Err(bad(l, what));
            }
            if !p.angle.is_finite() {
                return Err(bad(l, format!("the angle is not finite: {}", p.angle)));
            }
            if let Some(h) = p.h
                && !(h.is_finite() && h > 0.0)
            {
                return Err(bad(
                    l,
                    format!("the local size h must be positive and finite, got {h}"),
                ));
            }
            let n = p.shape.side_count();
            for (&k, name) in &p.sides {
                if k as usize >= n {
                    return Err(bad(
                        l,
                        if n == 0 {
                            format!(
                                "side {k} is named, but a circle or ellipse has one boundary: use name"
                            )
                        } else {
                            format!(
                                "side {k} is named, but the primitive has sides 0 to {}",
                                n - 1
                            )
                        },
                    ));
                }
                if name.is_empty() {
                    return Err(bad(l, format!("side {k} has an empty name")));
                }
            }
        }
        if !(self.grade.is_finite() && self.grade > 0.0) {
            return Err(bad(
                "",
                format!("grade must be positive and finite, got {}", self.grade),
            ));
        }
        self.parsed_formula().map(|_| ())
    }

    /// The domain as a [`Shape`] tree: each primitive [`Primitive::to_shape`], combined as
    /// the formula says (`+` [`Shape::Union`], `*` [`Shape::Intersection`], `-`
    /// [`Shape::Difference`]). Its leaf names are the labels (`R1.top`, `C1`, `P1.3`);
    /// [`Drawing::geometry`] adds the boundary names.
    pub fn to_shape(&self) -> Result<Shape, DrawingError> {
        self.check()?;
        let f = self.parsed_formula()?;
        Ok(self.shape_of(&f))
    }

    fn shape_of(&self, f: &Formula) -> Shape {
        match f {
            Formula::Label(l) => self
                .primitive(l)
                .map_or_else(|| Shape::Union(Vec::new()), Primitive::to_shape),
            Formula::Union(v) => Shape::Union(v.iter().map(|x| self.shape_of(x)).collect()),
            Formula::Intersection(v) => {
                Shape::Intersection(v.iter().map(|x| self.shape_of(x)).collect())
            }
            Formula::Difference(a, b) => {
                Shape::Difference(Box::new(self.shape_of(a)), Box::new(self.shape_of(b)))
            }
        }
    }

    fn names_of(&self, f: &Formula, out: &mut Vec<(String, bool)>) {
        match f {
            Formula::Label(l) => {
                if let Some(p) = self.primitive(l) {
                    out.extend(p.leaf_names_given());
                }
            }
            Formula::Union(v) | Formula::Intersection(v) => {
                v.iter().for_each(|x| self.names_of(x, out));
            }
            Formula::Difference(a, b) => {
                self.names_of(a, out);
                self.names_of(b, out);
            }
        }
    }

    /// The domain as a geometry whose boundary tags carry the names: each side named in
    /// [`Primitive::sides`], each primitive's [`Primitive::name`], the label-based name
    /// otherwise; pieces with the same name share one tag (one physical group in exports).
    /// Only the names the user gave are [`Distance::user_names`]: a primitive wholly covered
    /// by another (mid-edit) loses its label-based names without failing the mesh.
    pub fn geometry(&self) -> Result<NamedBoundary, DrawingError> {
        let shape = self.to_shape()?;
        let f = self.parsed_formula()?;
        let mut leaf = Vec::new();
        self.names_of(&f, &mut leaf);
        let names: Vec<String> = leaf.iter().map(|(n, _)| n.clone()).collect();
        let mut given: Vec<String> = Vec::new();
        for (n, g) in leaf {
            if g && !given.contains(&n) {
                given.push(n);
            }
        }
        let mut named = NamedBoundary::new(shape, &names);
        named.user_names = Some(given);
        Ok(named)
    }

    /// The bounding box of the domain: the box of the formula evaluated on the primitives'
    /// boxes (a union's box is the union of boxes, an intersection's their intersection, a
    /// difference's the first box).
    pub fn bbox(&self) -> Result<BBox, DrawingError> {
        self.check()?;
        let f = self.parsed_formula()?;
        let b = self.bbox_of(&f).ok_or_else(|| DrawingError::Primitive {
            label: String::new(),
            message: format!(
                "the formula {:?} intersects primitives whose boxes do not overlap: the domain is empty",
                self.formula
            ),
        })?;
        Ok(b)
    }

    fn bbox_of(&self, f: &Formula) -> Option<BBox> {
        match f {
            Formula::Label(l) => self.primitive(l).map(Primitive::bbox),
            Formula::Union(v) => v.iter().filter_map(|x| self.bbox_of(x)).reduce(join),
            Formula::Intersection(v) => {
                let mut it = v.iter().map(|x| self.bbox_of(x));
                let mut acc = it.next()??;
                for b in it {
                    acc = meet(acc, b?)?;
                }
                Some(acc)
            }
            Formula::Difference(a, _) => self.bbox_of(a),
        }
    }

    /// The primitives the formula uses with a local size, as `(shape, h)` in world
    /// coordinates.
    pub fn local_sizes(&self) -> Result<Vec<(Shape, f64)>, DrawingError> {
        let f = self.parsed_formula()?;
        Ok(f.labels()
            .iter()
            .filter_map(|l| self.primitive(l))
            .filter_map(|p| p.h.map(|h| (p.to_shape(), h)))
            .collect())
    }
}

fn join(a: BBox, b: BBox) -> BBox {
    BBox::new(
        [a.min[0].min(b.min[0]), a.min[1].min(b.min[1])],
        [a.max[0].max(b.max[0]), a.max[1].max(b.max[1])],
    )
}

fn meet(a: BBox, b: BBox) -> Option<BBox> {
    let m = BBox::new(
        [a.min[0].max(b.min[0]), a.min[1].max(b.min[1])],
        [a.max[0].min(b.max[0]), a.max[1].min(b.max[1])],
    );
    (m.min[0] < m.max[0] && m.min[1] < m.max[1]).then_some(m)
}

/// A [`Shape`] whose boundary tags are renamed: leaf `i` of the shape gets `names[i]`, and
/// leaves with equal names share one tag. Distances and gradients are the shape's, bit for bit.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedBoundary {
    shape: Shape,
    leaf_tag: Vec<u32>,
    names: Vec<String>,
    /// The names the user gave ([`Distance::user_names`]); `None`: all of `names`.
    user_names: Option<Vec<String>>,
}

impl NamedBoundary {
    /// Renames the leaves of `shape` (depth-first order, as [`Shape::leaf_names`]) to
    /// `leaf_names`. Missing names keep the shape's own.
    pub fn new(shape: Shape, leaf_names: &[String]) -> Self {
        let own = shape.leaf_names();
        let mut names: Vec<String> = Vec::new();
        let mut leaf_tag = Vec::with_capacity(own.len());
        for (i, o) in own.iter().enumerate() {
            let n = leaf_names.get(i).unwrap_or(o);
            let t = match names.iter().position(|x| x == n) {
                Some(t) => t,
                None => {
                    names.push(n.clone());
                    names.len() - 1
                }
            };
            leaf_tag.push(t as u32);
        }
        Self {
            shape,
            leaf_tag,
            names,
            user_names: None,
        }
    }

    /// The shape.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }
}

impl Distance for NamedBoundary {
    fn distance(&self, p: DVec2) -> f64 {
        self.shape.distance(p)
    }
    fn distance_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        self.shape.distance_many(ps, out);
    }
    fn gradient(&self, p: DVec2, h: f64) -> DVec2 {
        self.shape.gradient(p, h)
    }
    fn distance_gradient(&self, p: DVec2, h: f64) -> (f64, DVec2) {
        self.shape.distance_gradient(p, h)
    }
    fn boundary_tag(&self, p: DVec2) -> u32 {
        let leaf = self.shape.boundary_tag(p) as usize;
        self.leaf_tag.get(leaf).copied().unwrap_or(0)
    }
    fn tag_names(&self) -> Vec<String> {
        self.names.clone()
    }
    fn user_names(&self) -> Vec<String> {
        self.user_names
            .clone()
            .unwrap_or_else(|| self.names.clone())
    }
}

/// Serde helpers for an optional field written bare (`h: 0.5`, not `h: Some(0.5)`): used with
/// `default` and `skip_serializing_if = "Option::is_none"`.
pub(crate) mod bare_option {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// Writes the value inside (called only for `Some`).
    pub fn serialize<T: Serialize, S: Serializer>(v: &Option<T>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(x) => x.serialize(s),
            None => s.serialize_none(),
        }
    }

    /// Reads a bare value as `Some`.
    pub fn deserialize<'de, T: Deserialize<'de>, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<T>, D::Error> {
        T::deserialize(d).map(Some)
    }
}
