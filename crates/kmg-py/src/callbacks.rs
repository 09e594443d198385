//! Python callables as kmg-core's `Distance` and `SizeField`.
//!
//! A callable takes an `(n, 2)` float64 array and returns `n` values. kmg-core asks for
//! values in batches (`Distance::distance_many`, `distance_gradient_many`,
//! `SizeField::size_many`: Step 0's grid, the projection once per Newton iteration, the
//! rebuild's centroids, the polish a round of boundary nodes at a time), each batch one call.
//! Each callable also keeps a cache keyed by the exact bits of the point, filled in one call
//! where the binding knows the points ahead ([`PyFn::prefetch`]: `fh` at each step's edges, the
//! final projection); a point asked alone and not in the cache is a call with a `(1, 2)` or,
//! for a gradient, a `(3, 2)` array.
//!
//! An exception raised by the callable (or a result of the wrong shape) is kept, every later
//! evaluation returns NaN without calling Python again, and the binding raises the kept
//! exception as soon as the mesher returns.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use kmg_core::geometry::Distance;
use kmg_core::size::SizeField;
use kmg_core::{DVec2, MeshError};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyAnyMethods;

/// A multiply-rotate hasher (FxHash's) for the point cache: the keys are the bits of two
/// floats, so SipHash's resistance to chosen keys buys nothing and costs most of the time.
#[derive(Default)]
struct PointHasher(u64);

impl Hasher for PointHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut b = [0u8; 8];
            b[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(b));
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_usize(&mut self, x: usize) {
        self.write_u64(x as u64);
    }
}

type PointMap = HashMap<[u64; 2], f64, BuildHasherDefault<PointHasher>>;

/// The prefetched values: in the order they were asked for (kmg-core evaluates the bar
/// midpoints in bar order, so the next point is usually the one at `cursor`), with a hash map
/// built on the first point out of order.
#[derive(Default)]
struct Cache {
    seq: Vec<([u64; 2], f64)>,
    cursor: usize,
    map: Option<PointMap>,
}

impl Cache {
    fn get(&mut self, k: [u64; 2]) -> Option<f64> {
        if let Some(&(key, v)) = self.seq.get(self.cursor)
            && key == k
        {
            self.cursor += 1;
            return Some(v);
        }
        if self.seq.is_empty() {
            return None;
        }
        let seq = &self.seq;
        let map = self
            .map
            .get_or_insert_with(|| seq.iter().copied().collect());
        map.get(&k).copied()
    }

    /// Adds a value (recording, [`PyFn::record`]).
    fn push(&mut self, k: [u64; 2], v: f64) {
        self.seq.push((k, v));
        if let Some(map) = &mut self.map {
            map.insert(k, v);
        }
    }

    fn is_empty(&self) -> bool {
        self.seq.is_empty()
    }

    fn clear(&mut self) {
        self.seq.clear();
        self.cursor = 0;
        self.map = None;
    }
}

/// A Python callable `f(p) -> values` with its point cache and the first error it raised.
pub struct PyFn {
    func: Py<PyAny>,
    /// `"fd"` or `"fh"`, for messages.
    name: &'static str,
    cache: Mutex<Cache>,
    error: Mutex<Option<PyErr>>,
    failed: AtomicBool,
    /// Whether every value Python gives is added to the cache ([`PyFn::record`]).
    recording: AtomicBool,
    calls: AtomicU64,
    points: AtomicU64,
}

fn key(p: DVec2) -> [u64; 2] {
    [p.x.to_bits(), p.y.to_bits()]
}

impl PyFn {
    /// Wraps `func`; `name` appears in error messages.
    pub fn new(func: Py<PyAny>, name: &'static str) -> Self {
        Self {
            func,
            name,
            cache: Mutex::new(Cache::default()),
            error: Mutex::new(None),
            failed: AtomicBool::new(false),
            recording: AtomicBool::new(false),
            calls: AtomicU64::new(0),
            points: AtomicU64::new(0),
        }
    }

    /// Calls into Python so far and the points they carried.
    pub fn counts(&self) -> (u64, u64) {
        (
            self.calls.load(Ordering::Relaxed),
            self.points.load(Ordering::Relaxed),
        )
    }

    /// Sets the call counters to zero (at the start of a run).
    pub fn reset_counts(&self) {
        self.calls.store(0, Ordering::Relaxed);
        self.points.store(0, Ordering::Relaxed);
    }

    /// Takes the exception the callable raised, if any (the callable is usable again after).
    pub fn take_error(&self) -> Option<PyErr> {
        let e = self.error.lock().ok()?.take();
        self.failed.store(false, Ordering::Relaxed);
        e
    }

    fn call_py(&self, py: Python<'_>, ps: &[DVec2]) -> PyResult<Vec<f64>> {
        let n = ps.len();
        let flat: Vec<f64> = ps.iter().flat_map(|p| [p.x, p.y]).collect();
        let arr = Array2::from_shape_vec((n, 2), flat)
            .map_err(|e| PyValueError::new_err(e.to_string()))?
            .into_pyarray(py);
        self.calls.fetch_add(1, Ordering::Relaxed);
        self.points.fetch_add(n as u64, Ordering::Relaxed);
        let result = self.func.bind(py).call1((arr,))?;
        if result.is_none() {
            return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "{} returned None: it must return the n values at the points of the (n, 2) \
                 array it is given (a missing `return`?)",
                self.name
            )));
        }
        // The usual answer, a 1-d float64 array, is read as it is; anything else goes through
        // numpy.asarray (lists, other dtypes, (n, 1) columns, a scalar for every point).
        if let Ok(a) = result.extract::<PyReadonlyArray1<'_, f64>>()
            && a.len() == n
        {
            return Ok(a.as_array().iter().copied().collect());
        }
        let np = py.import("numpy")?;
        let a = np.call_method1("asarray", (&result, "float64"))?;
        let ndim: usize = a.getattr("ndim")?.extract()?;
        let a = if ndim == 0 {
            np.call_method1("full", (n, a))?
        } else {
            a.call_method1("reshape", (-1,))?
        };
        let a: PyReadonlyArray1<'_, f64> = a.extract()?;
        if a.len() != n {
            let shape = np.call_method1("shape", (&result,))?;
            return Err(PyValueError::new_err(format!(
                "{} returned an array of shape {shape} for {n} points: it must take an (n, 2) \
                 array and return n values",
                self.name
            )));
        }
        Ok(a.as_array().iter().copied().collect())
    }

    /// The values at `ps`, in one call (NaN everywhere once the callable has failed).
    pub fn eval(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        out.clear();
        if ps.is_empty() {
            return;
        }
        if !self.failed.load(Ordering::Relaxed) {
            match Python::attach(|py| self.call_py(py, ps)) {
                Ok(v) => {
                    if self.recording.load(Ordering::Relaxed)
                        && let Ok(mut cache) = self.cache.lock()
                    {
                        for (p, &x) in ps.iter().zip(&v) {
                            cache.push(key(*p), x);
                        }
                    }
                    out.extend(v);
                    return;
                }
                Err(e) => self.fail(e),
            }
        }
        out.resize(ps.len(), f64::NAN);
    }

    /// Makes every later evaluation NaN without calling Python (until [`PyFn::take_error`]):
    /// an interrupted computation on another thread then runs to its next check at once.
    pub fn halt(&self) {
        self.failed.store(true, Ordering::Relaxed);
    }

    fn fail(&self, e: PyErr) {
        if let Ok(mut slot) = self.error.lock()
            && slot.is_none()
        {
            *slot = Some(e);
        }
        self.failed.store(true, Ordering::Relaxed);
    }

    /// The value at `p`: from the cache, or one call.
    pub fn one(&self, p: DVec2) -> f64 {
        if let Some(v) = self.cache.lock().ok().and_then(|mut c| c.get(key(p))) {
            return v;
        }
        let mut out = Vec::with_capacity(1);
        self.eval(&[p], &mut out);
        out[0]
    }

    /// The values at several points: the cached ones, and the others in one call.
    pub fn some(&self, ps: &[DVec2]) -> Vec<f64> {
        let mut values = vec![f64::NAN; ps.len()];
        let mut missing = Vec::new();
        let empty = self.cache.lock().map_or(true, |c| c.is_empty());
        if empty {
            self.eval(ps, &mut values);
            return values;
        }
        if let Ok(mut cache) = self.cache.lock() {
            for (k, p) in ps.iter().enumerate() {
                match cache.get(key(*p)) {
                    Some(v) => values[k] = v,
                    None => missing.push(k),
                }
            }
        } else {
            missing.extend(0..ps.len());
        }
        if !missing.is_empty() {
            let asked: Vec<DVec2> = missing.iter().map(|&k| ps[k]).collect();
            let mut out = Vec::new();
            self.eval(&asked, &mut out);
            for (&k, v) in missing.iter().zip(out) {
                values[k] = v;
            }
        }
        values
    }

    /// Replaces the cache with the values at `ps`, evaluated in one call (the GIL is held).
    pub fn prefetch(&self, py: Python<'_>, ps: &[DVec2]) {
        if self.failed.load(Ordering::Relaxed) {
            return;
        }
        let values = if ps.is_empty() {
            Ok(Vec::new())
        } else {
            self.call_py(py, ps)
        };
        match values {
            Ok(v) => {
                if let Ok(mut cache) = self.cache.lock() {
                    cache.clear();
                    cache.seq.extend(ps.iter().map(|&p| key(p)).zip(v));
                }
            }
            Err(e) => self.fail(e),
        }
    }

    /// Runs `f` (which evaluates through this callable, e.g. a batched simulation of what the
    /// mesher is about to ask point by point) with every value it gets added to the cache.
    pub fn record<T>(&self, f: impl FnOnce() -> T) -> T {
        self.recording.store(true, Ordering::Relaxed);
        let r = f();
        self.recording.store(false, Ordering::Relaxed);
        r
    }

    /// Empties the cache.
    pub fn clear(&self) {
        if let Ok(mut cache) = self.cache.lock() {
            cache.clear();
        }
    }
}

/// A Python `fd` as the domain's signed distance.
pub struct PyDistance(pub std::sync::Arc<PyFn>);

impl Distance for PyDistance {
    fn distance(&self, p: DVec2) -> f64 {
        self.0.one(p)
    }

    fn distance_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        *out = self.0.some(ps);
    }

    /// Forward differences as kmg-core's default (the same arithmetic, so a typed expression of
    /// the same function gives the same bits), with the three points in one call.
    fn distance_gradient(&self, p: DVec2, h: f64) -> (f64, DVec2) {
        let v = self
            .0
            .some(&[p, p + DVec2::new(h, 0.0), p + DVec2::new(0.0, h)]);
        let d = v[0];
        (d, DVec2::new((v[1] - d) / h, (v[2] - d) / h))
    }

    fn gradient(&self, p: DVec2, h: f64) -> DVec2 {
        self.distance_gradient(p, h).1
    }

    /// The same forward differences at every point, all `3 n` points in one call: the
    /// boundary projection asks for this once per Newton iteration.
    fn distance_gradient_many(&self, ps: &[DVec2], h: f64, out: &mut Vec<(f64, DVec2)>) {
        let mut asked = Vec::with_capacity(3 * ps.len());
        for &p in ps {
            asked.extend([p, p + DVec2::new(h, 0.0), p + DVec2::new(0.0, h)]);
        }
        let v = self.0.some(&asked);
        out.clear();
        out.extend(v.chunks_exact(3).map(|v| {
            let d = v[0];
            (d, DVec2::new((v[1] - d) / h, (v[2] - d) / h))
        }));
    }
}

/// A Python `fh` as the relative size function.
pub struct PySize(pub std::sync::Arc<PyFn>);

impl SizeField for PySize {
    fn size(&self, p: DVec2) -> f64 {
        self.0.one(p)
    }

    /// The cached values, and the others in one call.
    fn size_many(&self, ps: &[DVec2], out: &mut Vec<f64>) {
        *out = self.0.some(ps);
    }
}

/// The exception a callable raised during the last mesher call, if any; the first of `fns`.
pub fn take_errors(fns: &[std::sync::Arc<PyFn>]) -> Option<PyErr> {
    let mut first = None;
    for f in fns {
        if let Some(e) = f.take_error() {
            first.get_or_insert(e);
        }
    }
    first
}

/// Step 0's hexagonal grid over the bbox (the points `Mesher::new` evaluates the size at):
/// kmg-core's own ([`kmg_core::hex_grid`]), used only to prefetch `fh`.
pub fn hex_grid(bbox: &kmg_core::BBox, h0: f64) -> Result<Vec<DVec2>, MeshError> {
    let (nx, ny) = kmg_core::start_grid_size(*bbox, h0)?;
    kmg_core::hex_grid(*bbox, h0, nx, ny)
}
