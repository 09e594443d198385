//! An SVG picture of the mesh: triangles filled by their quality q through the viridis colour
//! map (dark purple for the lowest q, yellow for q = 1), thin dark edges, the boundary in
//! black, and a legend with the colour bar and the mesh's counts. A mesh with regions
//! ([`Mesh::regions`], inner edges or region names of its own) is coloured by region instead
//! (a ten-colour categorical palette, repeated), its inner edges (interfaces, curves) drawn
//! as thick dark lines, and the legend lists each region's colour, name and triangle count.

use std::io::{self, Write};

use glam::DVec2;

use crate::mesh::Mesh;

/// Viridis (matplotlib's perceptually uniform map) sampled at ten evenly spaced points.
const VIRIDIS: [[u8; 3]; 10] = [
    [0x44, 0x01, 0x54],
    [0x48, 0x28, 0x78],
    [0x3e, 0x4a, 0x89],
    [0x31, 0x68, 0x8e],
    [0x26, 0x82, 0x8e],
    [0x1f, 0x9e, 0x89],
    [0x35, 0xb7, 0x79],
    [0x6d, 0xcd, 0x59],
    [0xb4, 0xde, 0x2c],
    [0xfd, 0xe7, 0x25],
];

/// The viridis colour at `s` in `[0, 1]` (clamped), as `#rrggbb`.
pub(crate) fn viridis(s: f64) -> String {
    let s = if s.is_finite() {
        s.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = s * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let c = |k: usize| (f64::from(a[k]) + (f64::from(b[k]) - f64::from(a[k])) * f).round() as u8;
    format!("#{:02x}{:02x}{:02x}", c(0), c(1), c(2))
}

/// Matplotlib's `tab10` categorical palette: region `r` gets colour `r % 10`.
const TAB10: [&str; 10] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];

/// The fill of region `r`.
pub(crate) fn region_colour(r: u32) -> &'static str {
    TAB10[r as usize % TAB10.len()]
}

/// Text for SVG: the markup characters as entities, control characters as spaces.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c if c.is_control() => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// The low end of the colour scale: q_min rounded down to a tenth, at most 0.9.
fn scale_low(q_min: f64) -> f64 {
    if q_min.is_finite() {
        ((q_min * 10.0).floor() / 10.0).clamp(0.0, 0.9)
    } else {
        0.0
    }
}

/// The SVG picture of `mesh` (see the module documentation), as a string.
pub fn svg_string(mesh: &Mesh) -> String {
    let mut s = String::new();
    // Writing into a string cannot fail.
    let _ = render(&mut s, mesh, &mesh.qualities());
    s
}

/// Writes the picture of `mesh`, whose triangle qualities are `q`, into `s`.
fn render(s: &mut impl std::fmt::Write, mesh: &Mesh, q: &[f64]) -> std::fmt::Result {
    let stats = crate::quality::QualityStats::of(q);
    let lo = scale_low(stats.q_min);
    let mut min = DVec2::splat(f64::INFINITY);
    let mut max = DVec2::splat(f64::NEG_INFINITY);
    for &p in &mesh.points {
        min = min.min(p);
        max = max.max(p);
    }
    let size = (max - min).max(DVec2::splat(1e-300));
    // The mesh fits a 800 × 800 box keeping its aspect ratio.
    let scale = 800.0 / size.x.max(size.y);
    let (w, h) = (size.x * scale, size.y * scale);
    let margin = 20.0;
    let legend_w = 170.0;
    let total_w = w + 2.0 * margin + legend_w;
    // A legend of regions: a line per region, then the counts.
    let by_region = super::has_regions(mesh);
    let legend_h = if by_region {
        24.0 + 20.0 * mesh.region_names.len() as f64 + 20.0 + 18.0 * 6.0
    } else {
        0.0
    };
    let total_h = h.max(360.0).max(legend_h) + 2.0 * margin;
    let screen_from_world = |p: DVec2| {
        DVec2::new(
            margin + (p.x - min.x) * scale,
            margin + (max.y - p.y) * scale,
        )
    };
    writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{total_w:.0}\" height=\"{total_h:.0}\" viewBox=\"0 0 {total_w:.0} {total_h:.0}\">"
    )?;
    writeln!(
        s,
        "<title>KMG mesh: {} nodes, {} triangles, q_min {:.3}</title>",
        mesh.points.len(),
        mesh.triangles.len(),
        stats.q_min
    )?;
    writeln!(s, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>")?;
    // Edge width: thinner for finer meshes.
    let mean_edge = (w * h / mesh.triangles.len().max(1) as f64).sqrt();
    let stroke = (mean_edge / 25.0).clamp(0.05, 0.8);
    writeln!(
        s,
        "<g id=\"triangles\" stroke=\"#303030\" stroke-width=\"{stroke:.3}\" stroke-linejoin=\"round\">"
    )?;
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let colour = if by_region {
            region_colour(mesh.region_of(t)).to_owned()
        } else {
            viridis((q[t] - lo) / (1.0 - lo))
        };
        write!(s, "<polygon points=\"")?;
        for (k, &v) in tri.iter().enumerate() {
            let p = screen_from_world(mesh.points[v as usize]);
            let sep = if k == 0 { "" } else { " " };
            write!(s, "{sep}{:.2},{:.2}", p.x, p.y)?;
        }
        writeln!(s, "\" fill=\"{colour}\"/>")?;
    }
    writeln!(s, "</g>")?;
    // The boundary: through its midpoints for 6-node meshes (a quadratic curve).
    write!(
        s,
        "<path id=\"boundary\" fill=\"none\" stroke=\"black\" stroke-width=\"{:.2}\" stroke-linecap=\"round\" d=\"",
        (3.0 * stroke).clamp(0.8, 2.0)
    )?;
    for (i, e) in mesh.boundary_edges.iter().enumerate() {
        let a = screen_from_world(mesh.points[e[0] as usize]);
        let b = screen_from_world(mesh.points[e[1] as usize]);
        write!(s, "M{:.2} {:.2}", a.x, a.y)?;
        match super::boundary_midpoint(mesh, i) {
            Some(m) => {
                let mid = screen_from_world(mesh.points[m as usize]);
                let c = mid * 2.0 - (a + b) * 0.5;
                write!(s, "Q{:.2} {:.2} {:.2} {:.2}", c.x, c.y, b.x, b.y)?;
            }
            None => {
                write!(s, "L{:.2} {:.2}", b.x, b.y)?;
            }
        }
    }
    writeln!(s, "\"/>")?;
    if by_region {
        return region_legend(
            s,
            mesh,
            &stats,
            w + 2.0 * margin + 10.0,
            margin,
            stroke,
            &screen_from_world,
        );
    }
    // Legend: colour bar from lo (bottom) to 1 (top), ticks every 0.1, the counts below.
    let lx = w + 2.0 * margin + 10.0;
    let (bar_top, bar_h, bar_w) = (margin + 24.0, 240.0, 22.0);
    writeln!(
        s,
        "<defs><linearGradient id=\"viridis\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">"
    )?;
    for i in 0..=20 {
        let f = f64::from(i) / 20.0;
        writeln!(s, "<stop offset=\"{f:.2}\" stop-color=\"{}\"/>", viridis(f))?;
    }
    writeln!(s, "</linearGradient></defs>")?;
    writeln!(
        s,
        "<g id=\"legend\" font-family=\"sans-serif\" font-size=\"13\" fill=\"black\">"
    )?;
    writeln!(
        s,
        "<text x=\"{lx:.1}\" y=\"{:.1}\" font-weight=\"bold\">quality q</text>",
        margin + 12.0
    )?;
    writeln!(
        s,
        "<rect x=\"{lx:.1}\" y=\"{bar_top:.1}\" width=\"{bar_w}\" height=\"{bar_h}\" fill=\"url(#viridis)\" stroke=\"black\" stroke-width=\"0.5\"/>"
    )?;
    let ticks = ((1.0 - lo) * 10.0).round() as u32;
    for i in 0..=ticks {
        let v = lo + f64::from(i) / 10.0;
        let y = bar_top + bar_h * (1.0 - (v - lo) / (1.0 - lo));
        writeln!(
            s,
            "<line x1=\"{:.1}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"black\"/><text x=\"{:.1}\" y=\"{:.1}\">{v:.1}</text>",
            lx + bar_w,
            lx + bar_w + 5.0,
            lx + bar_w + 8.0,
            y + 4.5
        )?;
    }
    let info = [
        format!("{} nodes", mesh.points.len()),
        format!(
            "{} triangles ({}-node)",
            mesh.triangles.len(),
            3 * u32::from(mesh.order())
        ),
        format!("{} boundary edges", mesh.boundary_edges.len()),
        format!("q min {:.3}", stats.q_min),
        format!("q mean {:.3}", stats.q_mean),
    ];
    for (i, line) in info.iter().enumerate() {
        writeln!(
            s,
            "<text x=\"{lx:.1}\" y=\"{:.1}\">{line}</text>",
            bar_top + bar_h + 28.0 + 18.0 * i as f64
        )?;
    }
    writeln!(s, "</g>")?;
    writeln!(s, "</svg>")
}

/// The inner edges as thick lines (through their midpoints for 6-node meshes), then the
/// legend of a picture coloured by region: a swatch, the name and the triangle count of each
/// region, then the counts.
fn region_legend(
    s: &mut impl std::fmt::Write,
    mesh: &Mesh,
    stats: &crate::quality::QualityStats,
    lx: f64,
    margin: f64,
    stroke: f64,
    screen_from_world: &dyn Fn(DVec2) -> DVec2,
) -> std::fmt::Result {
    write!(
        s,
        "<path id=\"inner-edges\" fill=\"none\" stroke=\"#202020\" stroke-width=\"{:.2}\" stroke-linecap=\"round\" d=\"",
        (3.0 * stroke).clamp(0.8, 2.0)
    )?;
    for j in 0..mesh.inner_edges.len() {
        let (l, n) = super::inner_line(mesh, j);
        let a = screen_from_world(mesh.points[l[0] as usize]);
        let b = screen_from_world(mesh.points[l[1] as usize]);
        write!(s, "M{:.2} {:.2}", a.x, a.y)?;
        if n == 3 {
            let mid = screen_from_world(mesh.points[l[2] as usize]);
            let c = mid * 2.0 - (a + b) * 0.5;
            write!(s, "Q{:.2} {:.2} {:.2} {:.2}", c.x, c.y, b.x, b.y)?;
        } else {
            write!(s, "L{:.2} {:.2}", b.x, b.y)?;
        }
    }
    writeln!(s, "\"/>")?;
    let names = super::region_names(mesh);
    let mut count = vec![0usize; names.len()];
    for t in 0..mesh.triangles.len() {
        if let Some(c) = count.get_mut(mesh.region_of(t) as usize) {
            *c += 1;
        }
    }
    writeln!(
        s,
        "<g id=\"legend\" font-family=\"sans-serif\" font-size=\"13\" fill=\"black\">"
    )?;
    writeln!(
        s,
        "<text x=\"{lx:.1}\" y=\"{:.1}\" font-weight=\"bold\">regions</text>",
        margin + 12.0
    )?;
    let top = margin + 24.0;
    for (r, name) in names.iter().enumerate() {
        let y = top + 20.0 * r as f64;
        writeln!(
            s,
            "<rect class=\"region\" x=\"{lx:.1}\" y=\"{y:.1}\" width=\"14\" height=\"14\" fill=\"{}\" stroke=\"black\" stroke-width=\"0.5\"/><text x=\"{:.1}\" y=\"{:.1}\">{} ({})</text>",
            region_colour(r as u32),
            lx + 20.0,
            y + 12.0,
            escape(name),
            count[r]
        )?;
    }
    let info = [
        format!("{} nodes", mesh.points.len()),
        format!(
            "{} triangles ({}-node)",
            mesh.triangles.len(),
            3 * u32::from(mesh.order())
        ),
        format!("{} boundary edges", mesh.boundary_edges.len()),
        format!("{} inner edges", mesh.inner_edges.len()),
        format!("q min {:.3}", stats.q_min),
        format!("q mean {:.3}", stats.q_mean),
    ];
    let below = top + 20.0 * names.len() as f64 + 20.0;
    for (i, line) in info.iter().enumerate() {
        writeln!(
            s,
            "<text x=\"{lx:.1}\" y=\"{:.1}\">{line}</text>",
            below + 18.0 * i as f64
        )?;
    }
    writeln!(s, "</g>")?;
    writeln!(s, "</svg>")
}

/// Writes the picture into `w` as it is made (no whole picture in memory).
pub(crate) fn write<W: Write>(w: &mut W, mesh: &Mesh) -> io::Result<()> {
    /// `fmt::Write` over an `io::Write`, keeping the first error.
    struct Adapter<'a, W> {
        w: &'a mut W,
        error: Option<io::Error>,
    }
    impl<W: Write> std::fmt::Write for Adapter<'_, W> {
        fn write_str(&mut self, text: &str) -> std::fmt::Result {
            self.w.write_all(text.as_bytes()).map_err(|e| {
                self.error.get_or_insert(e);
                std::fmt::Error
            })
        }
    }
    let q = super::try_qualities(mesh)?;
    let mut a = Adapter { w, error: None };
    render(&mut a, mesh, &q).map_err(|_| {
        a.error
            .take()
            .unwrap_or_else(|| io::Error::other("cannot format the picture"))
    })
}
