//! Parallelism as an explicit choice: [`Parallelism::Sequential`] or [`Parallelism::Rayon`].
//!
//! The helpers here split work into fixed chunks and write each result to its own slot, with
//! no reduction whose order depends on the thread schedule, so a parallel run gives the same
//! result as a sequential one, bit for bit.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Whether a kernel runs on the calling thread or on rayon's thread pool.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Parallelism {
    /// Everything on the calling thread.
    Sequential,
    /// Rayon's global thread pool (results identical to [`Parallelism::Sequential`]).
    #[default]
    Rayon,
}

impl Parallelism {
    /// Whether work is spread over threads.
    pub fn is_parallel(self) -> bool {
        self == Parallelism::Rayon
    }

    /// Calls `f(i, &mut out[i])` for every index of `out`.
    pub fn for_each_mut<T, F>(self, out: &mut [T], f: F)
    where
        T: Send,
        F: Fn(usize, &mut T) + Sync + Send,
    {
        match self {
            Parallelism::Sequential => out.iter_mut().enumerate().for_each(|(i, x)| f(i, x)),
            Parallelism::Rayon => out
                .par_iter_mut()
                .with_min_len(4096)
                .enumerate()
                .for_each(|(i, x)| f(i, x)),
        }
    }

    /// Calls `f(i, chunk)` for every chunk `out[i * size .. (i + 1) * size]` (the last one may
    /// be shorter). `size` must be > 0.
    pub fn for_each_chunk_mut<T, F>(self, out: &mut [T], size: usize, f: F)
    where
        T: Send,
        F: Fn(usize, &mut [T]) + Sync + Send,
    {
        let size = size.max(1);
        match self {
            Parallelism::Sequential => out.chunks_mut(size).enumerate().for_each(|(i, c)| f(i, c)),
            Parallelism::Rayon => out
                .par_chunks_mut(size)
                .with_min_len(1024)
                .enumerate()
                .for_each(|(i, c)| f(i, c)),
        }
    }

    /// Calls `f(i, a_chunk, b_chunk, c_chunk)` for the `i`-th chunks of `size` elements of three
    /// slices of equal length.
    pub fn for_each_chunk3_mut<A, B, C, F>(
        self,
        a: &mut [A],
        b: &mut [B],
        c: &mut [C],
        size: usize,
        f: F,
    ) where
        A: Send,
        B: Send,
        C: Send,
        F: Fn(usize, &mut [A], &mut [B], &mut [C]) + Sync + Send,
    {
        let size = size.max(1);
        match self {
            Parallelism::Sequential => a
                .chunks_mut(size)
                .zip(b.chunks_mut(size))
                .zip(c.chunks_mut(size))
                .enumerate()
                .for_each(|(i, ((x, y), z))| f(i, x, y, z)),
            Parallelism::Rayon => a
                .par_chunks_mut(size)
                .zip(b.par_chunks_mut(size))
                .zip(c.par_chunks_mut(size))
                .with_min_len(1024)
                .enumerate()
                .for_each(|(i, ((x, y), z))| f(i, x, y, z)),
        }
    }

    /// Appends `f(0), f(1), …, f(n - 1)` to `out`, in index order.
    pub fn extend_range<U, F>(self, out: &mut Vec<U>, n: usize, f: F)
    where
        U: Send,
        F: Fn(usize) -> U + Sync + Send,
    {
        match self {
            Parallelism::Sequential => out.extend((0..n).map(f)),
            Parallelism::Rayon => out.par_extend((0..n).into_par_iter().with_min_len(4096).map(f)),
        }
    }

    /// `(0..n).map(f).collect()`, in index order.
    pub fn map_range<U, F>(self, n: usize, f: F) -> Vec<U>
    where
        U: Send,
        F: Fn(usize) -> U + Sync + Send,
    {
        match self {
            Parallelism::Sequential => (0..n).map(f).collect(),
            Parallelism::Rayon => (0..n).into_par_iter().with_min_len(4096).map(f).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_modes_agree() {
        for par in [Parallelism::Sequential, Parallelism::Rayon] {
            let v = par.map_range(10_000, |i| (i as f64).sqrt());
            assert_eq!(v[9], 3.0);
            let mut w = vec![7.0];
            par.extend_range(&mut w, 10_000, |i| (i as f64).sqrt());
            assert_eq!(&w[1..], &v[..]);
            let mut out = vec![0usize; 10_001];
            par.for_each_mut(&mut out, |i, x| *x = 2 * i);
            assert!(out.iter().enumerate().all(|(i, &x)| x == 2 * i));
            let mut out = vec![0usize; 10_001];
            par.for_each_chunk_mut(&mut out, 4, |i, c| c.iter_mut().for_each(|x| *x = i));
            assert_eq!(out[10_000], 2500);
            assert_eq!(out[7], 1);
            let (mut a, mut b, mut c) = (vec![0; 9], vec![0; 9], vec![0; 9]);
            par.for_each_chunk3_mut(&mut a, &mut b, &mut c, 2, |i, x, y, z| {
                x.fill(i);
                y.fill(2 * i);
                z.fill(3 * i);
            });
            assert_eq!((a[8], b[8], c[8], a[3]), (4, 8, 12, 1));
        }
    }
}
