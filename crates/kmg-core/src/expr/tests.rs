//! The expression language's tests: values against closed forms, errors at their columns, the
//! batch against the point evaluation bit for bit.

use super::*;

fn ev(text: &str, x: f64, y: f64) -> f64 {
    Expression::distance(text)
        .unwrap_or_else(|e| panic!("{text}: {e}"))
        .eval(DVec2::new(x, y), None)
}

#[test]
fn arithmetic_follows_the_usual_rules() {
    assert_eq!(ev("1 + 2 * 3", 0.0, 0.0), 7.0);
    assert_eq!(ev("2 * 3 ^ 2", 0.0, 0.0), 18.0);
    assert_eq!(ev("8 / 2 / 2", 0.0, 0.0), 2.0);
    assert_eq!(ev("8 - 2 - 2", 0.0, 0.0), 4.0);
    assert_eq!(ev("2 * x / 4", 3.0, 0.0), 1.5);
    assert_eq!(ev("-x + 1", 3.0, 0.0), -2.0);
    assert_eq!(ev("x * -y", 3.0, 2.0), -6.0);
    assert_eq!(ev("2 ^ -x", 1.0, 0.0), 0.5);
    assert_eq!(ev("-(x^2)", 3.0, 0.0), -9.0);
    assert_eq!(ev("(-x)^2", 3.0, 0.0), 9.0);
    assert_eq!(ev("--x", 3.0, 0.0), 3.0);
    assert_eq!(ev(".5 + 1e-1 + 2.5E1", 0.0, 0.0), 0.5 + 0.1 + 25.0);
    assert_eq!(ev("sqrt(x)^2", 4.0, 0.0), 4.0);
    assert_eq!(ev("(x + y) * (x - y)", 3.0, 2.0), 5.0);
    assert!((ev("pi", 0.0, 0.0) - std::f64::consts::PI).abs() == 0.0);
}

#[test]
fn functions_match_rust() {
    let (x, y) = (0.3f64, -0.7f64);
    let cases: &[(&str, f64)] = &[
        ("sqrt(x^2 + y^2)", (x * x + y * y).sqrt()),
        ("abs(y)", y.abs()),
        ("exp(x) + ln(2) + log(3)", x.exp() + 2f64.ln() + 3f64.ln()),
        ("log10(100)", 2.0),
        ("sin(x) * cos(y) + tan(x)", x.sin() * y.cos() + x.tan()),
        (
            "asin(x) + acos(x) + atan(y)",
            x.asin() + x.acos() + y.atan(),
        ),
        (
            "sinh(x) + cosh(y) + tanh(x)",
            x.sinh() + y.cosh() + x.tanh(),
        ),
        ("atan2(y, x)", y.atan2(x)),
        (
            "pow(x, 3) + pow(2, .5) + x^2.5",
            x.powi(3) + 2f64.powf(0.5) + x.powf(2.5),
        ),
        ("hypot(x, y)", (x * x + y * y).sqrt()),
        ("min(x, y, 0.1)", y),
        ("max(x, y, 0.1)", x),
        (
            "dcircle(x, y, 1, 2, 0.5)",
            crate::distance::dcircle(DVec2::new(x, y), DVec2::new(1.0, 2.0), 0.5),
        ),
        (
            "drectangle(x, y, -1, 1, -0.5, 0.5)",
            crate::distance::drectangle(DVec2::new(x, y), -1.0, 1.0, -0.5, 0.5),
        ),
        ("ddiff(x, y)", crate::distance::ddiff(x, y)),
        ("dunion(x, y)", crate::distance::dunion(x, y)),
        ("dintersect(x, y)", crate::distance::dintersect(x, y)),
    ];
    for (text, want) in cases {
        let got = ev(text, x, y);
        assert!(
            (got - want).abs() <= 1e-15 * want.abs().max(1.0),
            "{text}: {got} vs {want}"
        );
    }
}

fn error(text: &str, kind: ExprKind) -> ExprError {
    match Expression::new(text, kind) {
        Ok(_) => panic!("{text:?} should be refused"),
        Err(e) => e,
    }
}

#[test]
fn mistakes_are_reported_with_their_column() {
    let d = ExprKind::Distance;
    let e = error("sqrt(sqr(x) + 1)", d);
    assert_eq!(e.to_string(), "unknown function `sqr` at column 6");
    let e = error("x + z", d);
    assert_eq!(e.column, 5);
    assert!(e.message.contains("unknown variable `z`"), "{e}");
    assert_eq!(error("(x + 1", d).to_string(), "unclosed `(` at column 1");
    assert_eq!(error("x + 1)", d).to_string(), "unmatched `)` at column 6");
    assert_eq!(error("x + * y", d).column, 5);
    assert_eq!(error("x y", d).column, 3);
    assert_eq!(error("x +", d).column, 3);
    assert_eq!(error("", d).column, 1);
    assert_eq!(
        error("2 % 3", d).to_string(),
        "unexpected character `%` at column 3"
    );
    assert_eq!(
        error("max(x)", d).to_string(),
        "`max` takes at least 2 arguments, got 1 at column 1"
    );
    assert_eq!(error("1 + atan2(x, y, 1)", d).column, 5);
    assert_eq!(error("dcircle(x, y, 0, 0)", d).column, 1);
    assert_eq!(error("sqrt()", d).column, 6);
    assert_eq!(error("max(x, )", d).column, 8);
    assert_eq!(error("(x, y)", d).column, 3);
    assert_eq!(error("()", d).column, 2);
    assert_eq!(error("sqrt + 1", d).column, 1);
    assert_eq!(error("-x^2", d).column, 1);
    assert_eq!(error("1 - -sin(x)^2", d).column, 5);
    assert_eq!(error("2^x^2", d).column, 4);
    assert_eq!(error("1e999", d).column, 1);
    // `d` belongs to size functions only.
    assert!(error("d(x, y)", d).message.contains("size function"));
    assert!(error("d + 1", d).message.contains("unknown variable"));
    assert!(Expression::size("1 + d(x, y) + d").is_ok());
}

#[test]
fn size_expressions_use_the_domain_distance() {
    let disc = crate::geometry::Shape::circle([0.0, 0.0], 1.0);
    let h = Expression::size("0.1 + abs(d) + d(x + 1, y)").unwrap();
    assert!(h.uses_domain_distance());
    let p = DVec2::new(0.25, 0.5);
    let want = 0.1 + disc.distance(p).abs() + disc.distance(p + DVec2::X);
    assert_eq!(h.eval(p, Some(&disc)), want);
    let ps: Vec<DVec2> = (0..200)
        .map(|i| DVec2::new(i as f64 * 0.01 - 1.0, 0.3))
        .collect();
    let mut out = Vec::new();
    h.eval_many(&ps, &mut out, Some(&disc));
    for (p, v) in ps.iter().zip(&out) {
        assert_eq!(v.to_bits(), h.eval(*p, Some(&disc)).to_bits());
    }
}

#[test]
fn batches_equal_single_points_bit_for_bit() {
    let e = Expression::distance(
        "max(max(sqrt(x^2+y^2)-1, -(sqrt((x+.4)^2+y^2)-.55)), -y) + 0*sin(x*y) + atan2(y, x)^3/100",
    )
    .unwrap();
    let ps: Vec<DVec2> = (0..1000)
        .map(|i| DVec2::new((i as f64 * 0.37).sin(), (i as f64 * 0.71).cos()))
        .collect();
    let mut out = Vec::new();
    e.eval_many(&ps, &mut out, None);
    assert_eq!(out.len(), ps.len());
    for (p, v) in ps.iter().zip(&out) {
        assert_eq!(v.to_bits(), e.eval(*p, None).to_bits(), "{p:?}");
    }
}

#[test]
fn common_parts_are_shared_and_constants_folded() {
    let e = Expression::distance("sqrt(x^2 + y^2) + sqrt(x^2 + y^2) + 2*3").unwrap();
    // x, y, x², y², +, sqrt, + (shared), 6, +
    assert_eq!(e.instruction_count(), 9);
}

/// Random expression trees rendered with the fewest parentheses the usual rules need,
/// with their values computed from the tree: the parser must read back the same tree.
struct Gen(u64);

impl Gen {
    fn u(&mut self, n: u64) -> u64 {
        // SplitMix64.
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        (z ^ (z >> 31)) % n
    }

    /// (text, precedence: 1 additive, 2 multiplicative, 3 unary minus, 4 power, 5 atom,
    /// value at (x, y)).
    fn tree(&mut self, depth: u32, x: f64, y: f64) -> (String, u8, f64) {
        let paren = |(t, p, v): (String, u8, f64), min: u8| {
            if p >= min {
                (t, v)
            } else {
                (format!("({t})"), v)
            }
        };
        let k = if depth == 0 { self.u(3) } else { self.u(9) };
        match k {
            0 => {
                let v = self.u(40) as f64 / 8.0;
                (format!("{v}"), 5, v)
            }
            1 => ("x".to_owned(), 5, x),
            2 => ("y".to_owned(), 5, y),
            3 | 4 => {
                let (a, av) = paren(self.tree(depth - 1, x, y), 1);
                let (b, bv) = paren(self.tree(depth - 1, x, y), 2);
                if k == 3 {
                    (format!("{a} + {b}"), 1, av + bv)
                } else {
                    (format!("{a} - {b}"), 1, av - bv)
                }
            }
            5 | 6 => {
                let (a, av) = paren(self.tree(depth - 1, x, y), 2);
                let (b, bv) = paren(self.tree(depth - 1, x, y), 3);
                if k == 5 {
                    (format!("{a}*{b}"), 2, av * bv)
                } else {
                    (format!("{a}/{b}"), 2, av / bv)
                }
            }
            7 => {
                let (a, av) = paren(self.tree(depth - 1, x, y), 5);
                (format!("-{a}"), 3, -av)
            }
            _ => {
                let (a, av) = paren(self.tree(depth - 1, x, y), 5);
                let n = self.u(3) as i32 + 1;
                (format!("{a}^{n}"), 4, av.powi(n))
            }
        }
    }
}

#[test]
fn precedence_and_associativity_read_back_the_tree() {
    let mut g = Gen(42);
    let (x, y) = (0.7, -1.3);
    for _ in 0..3000 {
        let seed = g.0;
        let (text, _, want) = g.tree(5, x, y);
        let got = ev(&text, x, y);
        let close = (got - want).abs() <= 1e-9 * want.abs().max(1.0)
            || (got.is_nan() && want.is_nan())
            || (got.is_infinite() && got == want);
        assert!(close, "{text}: {got} vs {want} (seed {seed})");
    }
}

#[test]
fn long_and_deep_expressions_are_bounded() {
    // Long but within the limits: compiles and evaluates (x + x + ... = 2000 x).
    let long = vec!["x"; 2000].join(" + ");
    assert_eq!(ev(&long, 1.0, 0.0), 2000.0);
    let deep = format!("{}x{}", "(".repeat(60), ")".repeat(60));
    assert_eq!(ev(&deep, 2.0, 0.0), 2.0);
    // Beyond them: an error, not a stack overflow.
    let too_long = vec!["x"; 3000].join(" + ");
    assert!(
        error(&too_long, ExprKind::Distance)
            .message
            .contains("too long")
    );
    let too_deep = format!("{}x{}", "sqrt(".repeat(100), ")".repeat(100));
    assert_eq!(error(&too_deep, ExprKind::Distance).column, 1 + 5 * 64);
}

#[test]
fn nan_propagates_through_min_and_max() {
    assert!(ev("max(0/0, 1)", 0.0, 0.0).is_nan());
    assert!(ev("min(1, 0/0)", 0.0, 0.0).is_nan());
    assert!(ev("ddiff(1, 0/0)", 0.0, 0.0).is_nan());
}

#[test]
fn serde_uses_the_text() {
    let e = Expression::distance("x + 1").unwrap();
    let s = ron::to_string(&e).unwrap();
    assert_eq!(s, "\"x + 1\"");
    let back: Expression = ron::from_str(&s).unwrap();
    assert_eq!(back, e);
    assert!(ron::from_str::<Expression>("\"sqr(x)\"").is_err());
    assert_eq!(take_last_error().map(|e| e.column), Some(1));
}
