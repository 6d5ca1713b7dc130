//! The hot path: |I ^ w_j| for every category, without materialising the complement code.
//!
//! Layout: each category is one block of `2 * padded` floats, `u` (the first half of w_j,
//! facing the input a) then `v` (the second half, facing the complement 1 - a), each
//! zero-padded from M up to `padded`, a multiple of [`LANES`]. With I = (a, 1 - a),
//! |I ^ w_j| = sum_i min(a_i, u_i) + min(1 - a_i, v_i); a zero pad adds min(x, 0) = 0, so
//! the padding is invisible in every sum and the inner loop needs no remainder.
//!
//! Determinism: the sums are accumulated in [`LANES`] fixed lanes and reduced in a fixed
//! tree, written as plain Rust (which never reassociates nor contracts floating point).
//! The AVX2 build of the same code therefore gives bit-identical results to the portable
//! one; it only runs the lanes in wider registers.

/// Accumulator lanes of the sums; also the padding quantum of a weight half.
///
/// 16 lanes keep two AVX2 (or four SSE) accumulators in flight, which hides the latency
/// of the floating-point add chain.
pub(crate) const LANES: usize = 16;

/// `x.min(y)` for finite values, without the NaN handling that blocks a plain `minps`.
#[inline(always)]
fn fmin(x: f32, y: f32) -> f32 {
    if x < y { x } else { y }
}

/// Reduces the lanes in a fixed order.
#[inline(always)]
fn reduce(mut acc: [f32; LANES]) -> f32 {
    let mut width = LANES / 2;
    while width > 0 {
        for k in 0..width {
            acc[k] += acc[k + width];
        }
        width /= 2;
    }
    acc[0]
}

/// Rounds a dimension up to the padding quantum.
pub(crate) fn padded_len(dim: usize) -> usize {
    dim.div_ceil(LANES) * LANES
}

/// The input split for the kernel: its full chunks, and its tail zero-padded to a whole
/// chunk (built once per input, not once per category, so that the per-category loop
/// has no copy and no remainder).
struct Input<'a> {
    chunks: &'a [[f32; LANES]],
    tail: Option<[f32; LANES]>,
}

impl<'a> Input<'a> {
    #[inline(always)]
    fn new(a: &'a [f32]) -> Self {
        let (chunks, rest) = a.as_chunks::<LANES>();
        // A zero pad meets a zero weight pad: min(0, 0) = min(1 - 0, 0) = 0.
        let tail = (!rest.is_empty()).then(|| {
            let mut t = [0.0f32; LANES];
            t[..rest.len()].copy_from_slice(rest);
            t
        });
        Input { chunks, tail }
    }
}

/// Categories matched together: one pass over the input serves this many weight
/// blocks, which halves the input loads and gives independent add chains to overlap.
const GROUP: usize = 4;

/// |I ^ w| for `G` consecutive categories of `blocks` (`G` blocks of `2 * padded`).
///
/// Each category's lanes see exactly the operations of a one-category pass, so the
/// result does not depend on how categories are grouped. (No closures here: they would
/// not inherit the caller's `target_feature` and stay out of line.)
#[inline(always)]
fn match_group<const G: usize>(a: &Input<'_>, blocks: &[f32], padded: usize) -> [f32; G] {
    let half = padded / LANES;
    let (w, _) = blocks.as_chunks::<LANES>();
    let mut acc = [[0.0f32; LANES]; G];
    for (c, x) in a.chunks.iter().enumerate() {
        group_step(&mut acc, x, w, half, c);
    }
    if let Some(x) = &a.tail {
        group_step(&mut acc, x, w, half, a.chunks.len());
    }
    let mut out = [0.0f32; G];
    for g in 0..G {
        out[g] = reduce(acc[g]);
    }
    out
}

/// Adds chunk `c` of the input against each of the `G` blocks in `w` (chunked weights,
/// `half` chunks per weight half) to the lanes.
#[inline(always)]
fn group_step<const G: usize>(
    acc: &mut [[f32; LANES]; G],
    x: &[f32; LANES],
    w: &[[f32; LANES]],
    half: usize,
    c: usize,
) {
    let mut y = [0.0f32; LANES];
    for k in 0..LANES {
        y[k] = 1.0 - x[k];
    }
    for g in 0..G {
        let p = &w[2 * g * half + c];
        let q = &w[(2 * g + 1) * half + c];
        for k in 0..LANES {
            acc[g][k] += fmin(x[k], p[k]) + fmin(y[k], q[k]);
        }
    }
}

/// The L1 norm |w| of one category's padded halves.
pub(crate) fn norm(u: &[f32], v: &[f32]) -> f32 {
    let mut acc = [0.0f32; LANES];
    for half in [u, v] {
        let (chunks, tail) = half.as_chunks::<LANES>();
        debug_assert!(tail.is_empty());
        for c in chunks {
            for k in 0..LANES {
                acc[k] += c[k];
            }
        }
    }
    reduce(acc)
}

/// Writes |I ^ w_j| of every category into `out` (one value per block).
#[inline(always)]
fn match_all_body(a: &[f32], weights: &[f32], padded: usize, out: &mut [f32]) {
    let a = Input::new(a);
    let block = 2 * padded;
    let groups = weights.chunks_exact(GROUP * block);
    let rest = groups.remainder();
    let mut outs = out.chunks_exact_mut(GROUP);
    for (blocks, o) in groups.zip(&mut outs) {
        o.copy_from_slice(&match_group::<GROUP>(&a, blocks, padded));
    }
    for (b, o) in rest.chunks_exact(block).zip(outs.into_remainder()) {
        *o = match_group::<1>(&a, b, padded)[0];
    }
}

/// The category of highest choice T_j = m_j / (alpha + |w_j|), lowest index on ties, as
/// `(j, T_j, m_j)`.
#[inline(always)]
fn best_body(
    a: &[f32],
    weights: &[f32],
    padded: usize,
    norms: &[f32],
    alpha: f32,
) -> Option<(usize, f32, f32)> {
    let a = Input::new(a);
    let block = 2 * padded;
    // (best index, its T, its match); T starts below any real choice value.
    let mut best = (usize::MAX, -1.0f32, 0.0f32);
    let groups = weights.chunks_exact(GROUP * block);
    let rest = groups.remainder();
    let mut j = 0;
    for blocks in groups {
        for m in match_group::<GROUP>(&a, blocks, padded) {
            consider(&mut best, j, m / (alpha + norms[j]), m);
            j += 1;
        }
    }
    for b in rest.chunks_exact(block) {
        let m = match_group::<1>(&a, b, padded)[0];
        consider(&mut best, j, m / (alpha + norms[j]), m);
        j += 1;
    }
    (j > 0).then_some(best)
}

/// Keeps the strictly better choice, so that ties stay with the lower index.
#[inline(always)]
fn consider(best: &mut (usize, f32, f32), j: usize, t: f32, m: f32) {
    if t > best.1 {
        *best = (j, t, m);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn match_all_avx2(a: &[f32], weights: &[f32], padded: usize, out: &mut [f32]) {
    match_all_body(a, weights, padded, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn best_avx2(
    a: &[f32],
    weights: &[f32],
    padded: usize,
    norms: &[f32],
    alpha: f32,
) -> Option<(usize, f32, f32)> {
    best_body(a, weights, padded, norms, alpha)
}

/// Whether the wide build may run here (detected once, then a cached atomic load).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn has_avx2() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}

/// |I ^ w_j| for every category block of `weights` into `out`.
pub(crate) fn match_all(a: &[f32], weights: &[f32], padded: usize, out: &mut [f32]) {
    debug_assert_eq!(weights.len(), 2 * padded * out.len());
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU supports AVX2, checked just above.
        unsafe { match_all_avx2(a, weights, padded, out) };
        return;
    }
    match_all_body(a, weights, padded, out);
}

/// The best category by choice value, as `(j, T_j, |I ^ w_j|)`; `None` without categories.
pub(crate) fn best(
    a: &[f32],
    weights: &[f32],
    padded: usize,
    norms: &[f32],
    alpha: f32,
) -> Option<(usize, f32, f32)> {
    debug_assert_eq!(weights.len(), 2 * padded * norms.len());
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU supports AVX2, checked just above.
        return unsafe { best_avx2(a, weights, padded, norms, alpha) };
    }
    best_body(a, weights, padded, norms, alpha)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive_match(a: &[f32], u: &[f32], v: &[f32]) -> f64 {
        a.iter()
            .enumerate()
            .map(|(i, &x)| f64::from(x.min(u[i])) + f64::from((1.0 - x).min(v[i])))
            .sum()
    }

    fn block(u: &[f32], v: &[f32], padded: usize) -> Vec<f32> {
        let mut b = vec![0.0; 2 * padded];
        b[..u.len()].copy_from_slice(u);
        b[padded..padded + v.len()].copy_from_slice(v);
        b
    }

    #[test]
    fn match_agrees_with_the_definition_for_every_tail_length() {
        for dim in [1usize, 2, 15, 16, 17, 31, 32, 33, 185] {
            let padded = padded_len(dim);
            let a: Vec<f32> = (0..dim).map(|i| ((i * 37) % 101) as f32 / 100.0).collect();
            let u: Vec<f32> = (0..dim).map(|i| ((i * 53) % 97) as f32 / 96.0).collect();
            let v: Vec<f32> = (0..dim).map(|i| ((i * 11) % 89) as f32 / 88.0).collect();
            let w = block(&u, &v, padded);
            let mut out = [0.0f32; 1];
            match_all(&a, &w, padded, &mut out);
            let want = naive_match(&a, &u, &v);
            assert!(
                (f64::from(out[0]) - want).abs() < 1e-4 * dim as f64,
                "dim {dim}"
            );
            let n = norm(&w[..padded], &w[padded..]);
            let (j, t, m) = best(&a, &w, padded, &[n], 0.001).expect("one category");
            assert_eq!((j, m.to_bits()), (0, out[0].to_bits()));
            assert_eq!(t.to_bits(), (m / (0.001 + n)).to_bits());
        }
    }

    #[test]
    fn portable_and_dispatched_builds_are_bit_identical() {
        let dim = 185;
        let padded = padded_len(dim);
        let a: Vec<f32> = (0..dim).map(|i| (i as f32 * 0.618).fract()).collect();
        let mut w = Vec::new();
        for j in 0..7 {
            let u: Vec<f32> = (0..dim).map(|i| ((i + j) as f32 * 0.377).fract()).collect();
            let v: Vec<f32> = (0..dim).map(|i| ((i * j) as f32 * 0.123).fract()).collect();
            w.extend(block(&u, &v, padded));
        }
        let mut fast = vec![0.0; 7];
        let mut portable = vec![0.0; 7];
        match_all(&a, &w, padded, &mut fast);
        match_all_body(&a, &w, padded, &mut portable);
        let bits = |x: &[f32]| x.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&fast), bits(&portable));
        // Grouping categories changes nothing either: each block alone gives the same.
        for (j, b) in w.chunks_exact(2 * padded).enumerate() {
            let mut one = [0.0f32];
            match_all(&a, b, padded, &mut one);
            assert_eq!(one[0].to_bits(), fast[j].to_bits(), "category {j}");
        }
        // And the choice agrees with the matches it is computed from.
        let norms: Vec<f32> = w
            .chunks_exact(2 * padded)
            .map(|b| norm(&b[..padded], &b[padded..]))
            .collect();
        let (j, t, m) = best(&a, &w, padded, &norms, 0.001).unwrap();
        let ts: Vec<f32> = fast
            .iter()
            .zip(&norms)
            .map(|(m, n)| m / (0.001 + n))
            .collect();
        let want = (0..7).fold(0, |b, k| if ts[k] > ts[b] { k } else { b });
        assert_eq!(
            (j, t.to_bits(), m.to_bits()),
            (want, ts[want].to_bits(), fast[want].to_bits())
        );
    }

    #[test]
    fn ties_go_to_the_lowest_index() {
        let padded = padded_len(3);
        let one = block(&[0.5, 0.5, 0.5], &[0.5, 0.5, 0.5], padded);
        let w = [one.clone(), one].concat();
        let n = norm(&w[..padded], &w[padded..2 * padded]);
        let (j, _, _) = best(&[0.5, 0.5, 0.5], &w, padded, &[n, n], 0.001).unwrap();
        assert_eq!(j, 0);
        assert_eq!(best(&[0.5], &[], padded_len(1), &[], 0.001), None);
    }
}
