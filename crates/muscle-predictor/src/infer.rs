//! Single-row inference for [`crate::Predictor`]: the eval-mode network folded into a chain of dense
//! layers, evaluated with plain dot products.
//!
//! Why: `nn`'s batched forward multiplies through `matrixmultiply::sgemm`, which packs the weight
//! matrix on every call — right for training batches, but for one row it costs ≈ 60 µs on a 2×256
//! network, far over the 20 µs budget of one augmented env step. This is not a second MLP: it is an
//! inference-only view built once from an `nn::Mlp` (the network is still trained, stored and loaded
//! by `nn`), with the eval-mode algebra folded in:
//!
//! - input standardisation `z = (x − m)/s` into the first dense layer: `W' = W·diag(1/s)`,
//!   `b' = b − W'·m`;
//! - batch normalisation in eval mode `y = γ·(z − μ)/√(σ² + ε) + β` (running statistics; nn's
//!   formula) into the dense layer before it: `W' = diag(k)·W`, `b' = k·(b − μ) + β`, `k = γ/√(σ² + ε)`;
//! - dropout is the identity in eval mode.
//!
//! Folding is done in f64; every layer's weights are then rounded to bfloat16 (see
//! [`FoldedMlp`]), so results agree with `Mlp::infer` to that rounding (tested), not bit for bit. The
//! matrix–vector products run 16-wide on AVX-512F, 8-wide on AVX2 + FMA + F16C (detected at run time)
//! or portably; all three multiply by the same weights, so they differ only in the last bits of the
//! summation order (each is deterministic).

use nn::{Layer, Mlp, fast_tanh};

use crate::error::PredictorError;
use crate::split::Standardizer;

/// Activation after a folded dense layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Act {
    None,
    Relu,
    Tanh,
}

/// One folded dense layer `y = act(W·x + b)`, `W` row-major `(outputs, inputs)`.
#[derive(Debug, Clone, PartialEq)]
struct Dense {
    inputs: usize,
    outputs: usize,
    weight: Vec<f64>,
    bias: Vec<f64>,
    act: Act,
}

/// A folded dense layer in f32, as evaluated.
#[derive(Debug, Clone, PartialEq)]
struct Dense32 {
    inputs: usize,
    outputs: usize,
    /// The weights evaluated, row-major: the bfloat16 values widened back to f32, so every code path
    /// multiplies by the same numbers.
    weight: Vec<f32>,
    /// The same weights packed for the SIMD kernels.
    packed: Packing,
    bias: Vec<f32>,
    act: Act,
}

/// bfloat16 weights two per `u32`, `hi << 16 | lo`, arranged so that shifting or masking a vector
/// of entries yields the f32 weights of two contiguous ranges.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))] // read by the x86-64 kernels only
enum Packing {
    /// Row-major blocks (layers with at least as many inputs as outputs): per row and per block of
    /// 32 columns `c`, 16 entries `w[c + 16 + j] << 16 | w[c + j]`. Rows are stored in groups of
    /// [`ROW_GROUP`], their blocks interleaved (group, then block, then row), so a kernel evaluating a
    /// group reads one sequential stream; rows past the last full group follow one after another.
    /// Columns past the last full block are not packed (read from `weight`).
    Rows(Entries),
    /// Column-major blocks (layers widening their input, like the first): per input `i` and per
    /// block of 32 outputs `o`, 16 entries `w[o + 16 + j][i] << 16 | w[o + j][i]`. Outputs past the
    /// last full block are not packed (read from `weight`).
    Columns(Entries),
}

/// 16 four-byte values on one 64-byte cache line.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
struct Line<T>([T; 16]);

/// Values on cache-line boundaries, so no 64-byte vector load straddles two lines: the packed
/// weights (`u32` entries, a whole 32-weight block per line) and the activation scratch (`f32`).
#[derive(Debug, Clone, PartialEq)]
struct Lines<T>(Vec<Line<T>>);

/// Packed bfloat16 entries (see [`Packing`]).
type Entries = Lines<u32>;

impl<T: Copy + Default> Lines<T> {
    /// `values` padded with `T::default()` to whole lines.
    fn from_values(values: &[T]) -> Lines<T> {
        let mut lines = vec![Line([T::default(); 16]); values.len().div_ceil(16)];
        for (line, chunk) in lines.iter_mut().zip(values.chunks(16)) {
            line.0[..chunk.len()].copy_from_slice(chunk);
        }
        Lines(lines)
    }

    /// The values in order (including the padding).
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))] // read by the x86-64 kernels only
    fn as_slice(&self) -> &[T] {
        // SAFETY: `Line<T>` is `repr(C)` around `[T; 16]`; for the 4-byte `T` used here it has no
        // padding (64 bytes, 64-aligned), so the lines are a contiguous array of 16·len `T`s.
        unsafe { std::slice::from_raw_parts(self.0.as_ptr().cast::<T>(), self.0.len() * 16) }
    }

    /// [`Lines::as_slice`], mutable.
    fn as_mut_slice(&mut self) -> &mut [T] {
        // SAFETY: as in `as_slice`.
        unsafe {
            std::slice::from_raw_parts_mut(self.0.as_mut_ptr().cast::<T>(), self.0.len() * 16)
        }
    }
}

/// Columns per packed block (see [`Packing`]).
const PACK: usize = 32;
/// Rows per interleaved group of a packed layer, evaluated together by the kernels.
const ROW_GROUP: usize = 4;

/// The instruction set the forward pass was compiled for, detected at run time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))] // only x86-64 has SIMD kernels
enum Isa {
    /// Plain Rust (auto-vectorised for the build target).
    Portable,
    /// AVX2 + FMA: 8-wide fused multiply-adds.
    Avx2,
    /// AVX-512F: 16-wide fused multiply-adds.
    Avx512,
}

/// A scratch buffer of [`FoldedMlp::forward`] on cache-line boundaries (the kernels load 64-byte
/// vectors of the activations).
#[derive(Debug, Clone)]
pub struct ScratchBuffer(Lines<f32>);

impl ScratchBuffer {
    /// A zeroed buffer of at least `len` values.
    pub fn new(len: usize) -> ScratchBuffer {
        ScratchBuffer(Lines::from_values(&vec![0.0; len]))
    }

    /// The values.
    pub fn as_mut_slice(&mut self) -> &mut [f32] {
        self.0.as_mut_slice()
    }
}

/// One dense layer of the served network ([`FoldedMlp::served_layers`]): y = act(W·x + b).
#[derive(Debug, Clone, PartialEq)]
pub struct ServedLayer {
    /// Inputs of the layer.
    pub inputs: usize,
    /// Outputs of the layer.
    pub outputs: usize,
    /// W, row-major `outputs × inputs` (bfloat16-exact f32 values).
    pub weight: Vec<f32>,
    /// b.
    pub bias: Vec<f32>,
    /// `none`, `relu` or `tanh` (tfa evaluates tanh with `nn::fast_tanh`, within 1e-6 of tanh).
    pub activation: &'static str,
}

/// The folded network.
///
/// Every weight is stored in bfloat16, with inputs, activations and sums in f32. Why: one
/// prediction reads every weight once, and the 3×512 network's 2.3 MB of f32 weights do not fit a
/// core's L2 cache, so the pass ran at L3 bandwidth (81 µs; issue 6 asks ≤ 20 µs). In 16 bits they
/// take half the bytes and stay cached (the pass is then bound by L2 bandwidth: 17 µs on the 2-core
/// Xeon VM, with every packed block and scratch buffer on cache lines). bfloat16 rather than IEEE binary16 because widening it is a shift or a mask (no
/// conversion instruction) and because it keeps f32's exponent range, which the folded input
/// standardisation needs. The rounding (relative ≤ 2⁻⁹ per weight)
/// changes predictions by ≈ 1e-3 of their scale, small against the predictor's own error (test MAE
/// ≈ 0.02–0.08); `tfa predict-muscles train` reports the test MAE of the served network next to the
/// f32 one.
#[derive(Debug, Clone, PartialEq)]
pub struct FoldedMlp {
    layers: Vec<Dense32>,
    max_width: usize,
    /// Detected once, in [`FoldedMlp::new`].
    isa: Isa,
}

impl FoldedMlp {
    /// Folds `mlp` (expecting standardised inputs) and `standardizer` into dense layers. Fails for
    /// layer orders the fold does not cover (batch norm or an activation not following a dense
    /// layer); every architecture of [`crate::Arch`] is covered.
    pub fn new(mlp: &Mlp, standardizer: &Standardizer) -> Result<FoldedMlp, PredictorError> {
        let unsupported = |i: usize, what: &str| {
            PredictorError::Invalid(format!(
                "layer {i}: {what} cannot be folded for single-row inference (expected dense → [batch norm] → [activation] → [dropout] blocks)"
            ))
        };
        let mut dense: Vec<Dense> = Vec::new();
        for (i, layer) in mlp.layers().iter().enumerate() {
            match layer {
                Layer::Linear(l) => dense.push(Dense {
                    inputs: l.inputs(),
                    outputs: l.outputs(),
                    weight: l.weight.as_slice().iter().map(|&w| w as f64).collect(),
                    bias: l.bias.as_slice().iter().map(|&b| b as f64).collect(),
                    act: Act::None,
                }),
                Layer::BatchNorm(b) => {
                    let d = dense
                        .last_mut()
                        .filter(|d| d.act == Act::None)
                        .ok_or_else(|| unsupported(i, "batch norm"))?;
                    for o in 0..d.outputs {
                        let k = b.gamma.as_slice()[o] as f64
                            / (b.running_var[o] as f64 + b.eps as f64).sqrt();
                        d.weight[o * d.inputs..(o + 1) * d.inputs]
                            .iter_mut()
                            .for_each(|w| *w *= k);
                        d.bias[o] = k * (d.bias[o] - b.running_mean[o] as f64)
                            + b.beta.as_slice()[o] as f64;
                    }
                }
                Layer::Relu(_) | Layer::Tanh(_) => {
                    let d = dense
                        .last_mut()
                        .filter(|d| d.act == Act::None)
                        .ok_or_else(|| unsupported(i, "an activation"))?;
                    d.act = if matches!(layer, Layer::Relu(_)) {
                        Act::Relu
                    } else {
                        Act::Tanh
                    };
                }
                Layer::Dropout(..) => {}
            }
        }
        let first = dense
            .first_mut()
            .ok_or_else(|| unsupported(0, "a network without dense layers"))?;
        for o in 0..first.outputs {
            let row = &mut first.weight[o * first.inputs..(o + 1) * first.inputs];
            let mut shift = 0.0;
            for ((w, &m), &s) in row
                .iter_mut()
                .zip(&standardizer.mean)
                .zip(&standardizer.std)
            {
                *w /= s as f64;
                shift += *w * m as f64;
            }
            first.bias[o] -= shift;
        }
        let max_width = dense
            .iter()
            .map(|d| d.outputs.max(d.inputs))
            .max()
            .unwrap_or(0);
        Ok(FoldedMlp {
            layers: dense.iter().map(pack).collect(),
            max_width,
            isa: detect_isa(),
        })
    }

    /// The layers as served, for readers outside tfa (`tfa export-policy`): each folded dense
    /// layer's weights exactly as the forward pass uses them (bfloat16 values widened to f32,
    /// row-major `outputs × inputs`), its f32 bias and its activation. The input standardisation is
    /// folded into the first layer, so the layers take the raw inputs.
    pub fn served_layers(&self) -> Vec<ServedLayer> {
        self.layers
            .iter()
            .map(|d| ServedLayer {
                inputs: d.inputs,
                outputs: d.outputs,
                weight: d.weight.clone(),
                bias: d.bias.clone(),
                activation: match d.act {
                    Act::None => "none",
                    Act::Relu => "relu",
                    Act::Tanh => "tanh",
                },
            })
            .collect()
    }

    /// Length of each of the two scratch buffers [`FoldedMlp::forward`] needs.
    pub fn scratch_len(&self) -> usize {
        self.max_width
    }

    /// `out ← network(input)` using the two scratch buffers `a`, `b` (each at least
    /// [`FoldedMlp::scratch_len`] long); no allocation.
    pub fn forward(&self, input: &[f32], out: &mut [f32], a: &mut [f32], b: &mut [f32]) {
        match self.isa {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Isa::Avx512` is detected only when the running CPU reports AVX-512F.
            Isa::Avx512 => unsafe { self.forward_avx512(input, out, a, b) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Isa::Avx2` is detected only when the CPU reports AVX2 and FMA.
            Isa::Avx2 => unsafe { self.forward_avx2(input, out, a, b) },
            _ => self.forward_with(input, out, a, b, |d, x, y| dense_rows(d, x, y, dot)),
        }
    }

    /// [`FoldedMlp::forward`] compiled for AVX2 + FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn forward_avx2(&self, input: &[f32], out: &mut [f32], a: &mut [f32], b: &mut [f32]) {
        self.forward_with(input, out, a, b, |d, x, y| match &d.packed {
            // SAFETY: this function runs only where AVX2 and FMA are present.
            Packing::Rows(p) => unsafe { simd::dense_packed_avx2(p.as_slice(), d, x, y) },
            // Column-packed layers are the small first ones; AVX2 evaluates them by rows.
            Packing::Columns(_) => dense_rows(d, x, y, dot_fma),
        });
    }

    /// [`FoldedMlp::forward`] compiled for AVX-512F.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    fn forward_avx512(&self, input: &[f32], out: &mut [f32], a: &mut [f32], b: &mut [f32]) {
        self.forward_with(input, out, a, b, |d, x, y| match &d.packed {
            // SAFETY: this function runs only where AVX-512F is present.
            Packing::Rows(p) => unsafe { simd::dense_packed_avx512(p.as_slice(), d, x, y) },
            // SAFETY: as above (AVX-512F present).
            Packing::Columns(p) => unsafe {
                simd::dense_packed_columns_avx512(p.as_slice(), d, x, y)
            },
        });
    }

    /// The layer loop; `dense(layer, x, y)` writes `y ← W·x + b` (before the activation).
    #[inline(always)]
    fn forward_with(
        &self,
        input: &[f32],
        out: &mut [f32],
        a: &mut [f32],
        b: &mut [f32],
        dense: impl Fn(&Dense32, &[f32], &mut [f32]),
    ) {
        let (mut cur, mut next) = (a, b);
        cur[..input.len()].copy_from_slice(input);
        for d in &self.layers {
            let y = &mut next[..d.outputs];
            dense(d, &cur[..d.inputs], y);
            match d.act {
                Act::None => {}
                Act::Relu => y.iter_mut().for_each(|v| *v = v.max(0.0)),
                Act::Tanh => y.iter_mut().for_each(|v| *v = fast_tanh(*v)),
            }
            std::mem::swap(&mut cur, &mut next);
        }
        out.copy_from_slice(&cur[..out.len()]);
    }
}

/// `y ← W·x + b` with one dot product per row (on the f32 weights).
#[inline(always)]
fn dense_rows(d: &Dense32, x: &[f32], y: &mut [f32], dot: impl Fn(&[f32], &[f32]) -> f32) {
    for ((y, row), &bias) in y
        .iter_mut()
        .zip(d.weight.chunks_exact(d.inputs))
        .zip(&d.bias)
    {
        *y = bias + dot(row, x);
    }
}

/// Rounds a folded layer's weights to bfloat16 and packs them (see [`Packing`]).
fn pack(d: &Dense) -> Dense32 {
    let (n, m) = (d.inputs, d.outputs);
    let bf16 = |w: f64| u32::from(half::bf16::from_f64(w).to_bits());
    let w = |row: usize, col: usize| bf16(d.weight[row * n + col]);
    let mut packed = Vec::with_capacity(n * m / 2);
    let packing = if n < m {
        for i in 0..n {
            for o in (0..m / PACK * PACK).step_by(PACK) {
                packed.extend((0..PACK / 2).map(|j| w(o + PACK / 2 + j, i) << 16 | w(o + j, i)));
            }
        }
        Packing::Columns(Entries::from_values(&packed))
    } else {
        let mut push_block = |row: usize, c: usize| {
            packed.extend((0..PACK / 2).map(|j| w(row, c + PACK / 2 + j) << 16 | w(row, c + j)));
        };
        let (grouped, blocks) = (m / ROW_GROUP * ROW_GROUP, n / PACK);
        for g in (0..grouped).step_by(ROW_GROUP) {
            for c in (0..blocks * PACK).step_by(PACK) {
                (g..g + ROW_GROUP).for_each(|row| push_block(row, c));
            }
        }
        for row in grouped..m {
            for c in (0..blocks * PACK).step_by(PACK) {
                push_block(row, c);
            }
        }
        Packing::Rows(Entries::from_values(&packed))
    };
    Dense32 {
        inputs: n,
        outputs: m,
        weight: d
            .weight
            .iter()
            .map(|&v| f32::from_bits(bf16(v) << 16))
            .collect(),
        packed: packing,
        bias: d.bias.iter().map(|&b| b as f32).collect(),
        act: d.act,
    }
}

/// The instruction set of this CPU.
fn detect_isa() -> Isa {
    #[cfg(target_arch = "x86_64")]
    {
        let avx2_fma =
            std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
        if avx2_fma && std::is_x86_feature_detected!("avx512f") {
            return Isa::Avx512;
        }
        if avx2_fma {
            return Isa::Avx2;
        }
    }
    Isa::Portable
}

/// Packed bfloat16 matrix–vector kernels (and the AVX-512 f32 one). A group of [`ROW_GROUP`] rows
/// at a time: independent accumulator chains hide the fused multiply-add latency and share each
/// load of `x`; the columns past the last full block come from the f32 copy of the same weights.
#[cfg(target_arch = "x86_64")]
mod simd {
    use super::{Dense32, PACK, ROW_GROUP};
    use std::arch::x86_64::*;

    /// `u32` entries of a packed block.
    const ENTRIES: usize = PACK / 2;

    /// The first row of each unit the row kernels evaluate, and whether it is a whole
    /// [`ROW_GROUP`] (else a single row past the last group).
    fn row_blocks(d: &Dense32) -> impl Iterator<Item = (usize, bool)> {
        let grouped = d.outputs / ROW_GROUP * ROW_GROUP;
        let groups = (0..grouped).step_by(ROW_GROUP).map(|r| (r, true));
        groups.chain((grouped..d.outputs).map(|r| (r, false)))
    }

    /// Where row `row`'s packed blocks start and the step from one block to the next.
    fn row_stream(d: &Dense32, row: usize) -> (usize, usize) {
        let blocks = d.inputs / PACK;
        let grouped = d.outputs / ROW_GROUP * ROW_GROUP;
        if row < grouped {
            let group_start = row / ROW_GROUP * ROW_GROUP * blocks * ENTRIES;
            (group_start + row % ROW_GROUP * ENTRIES, ROW_GROUP * ENTRIES)
        } else {
            (
                grouped * blocks * ENTRIES + (row - grouped) * blocks * ENTRIES,
                ENTRIES,
            )
        }
    }

    /// `y ← W·x + b` for a packed bfloat16 layer, one 32-column block per step.
    ///
    /// # Safety
    /// The CPU must support AVX-512F; `packed`, `x`, `y` must match `d`'s shape.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn dense_packed_avx512(
        packed: &[u32],
        d: &Dense32,
        x: &[f32],
        y: &mut [f32],
    ) {
        check_packed(packed, d, x, y);
        for (r, whole_group) in row_blocks(d) {
            // SAFETY: the rows exist (`row_blocks`); the shapes were checked above.
            unsafe {
                if whole_group {
                    packed_rows_avx512::<ROW_GROUP>(packed, d, x, y, r)
                } else {
                    packed_rows_avx512::<1>(packed, d, x, y, r)
                }
            }
        }
    }

    /// Rows `r .. r + R` of [`dense_packed_avx512`] (a constant `R` keeps the accumulators in
    /// registers).
    ///
    /// # Safety
    /// AVX-512F; rows `r .. r + R` exist and the shapes match.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn packed_rows_avx512<const R: usize>(
        packed: &[u32],
        d: &Dense32,
        x: &[f32],
        y: &mut [f32],
        r: usize,
    ) {
        let blocks = d.inputs / PACK;
        // Rows r .. r + R are consecutive entries of one stream (a group, or a single row).
        let (start, step) = row_stream(d, r);
        let high = _mm512_set1_epi32(0xFFFF_0000u32 as i32);
        let mut lo_acc = [_mm512_setzero_ps(); R];
        let mut hi_acc = [_mm512_setzero_ps(); R];
        for b in 0..blocks {
            // SAFETY: block b covers x[32b .. 32b + 32] ⊆ x, and the R rows' entries
            // [start + b·step, + R·16) lie inside `packed` (shapes checked by the caller).
            let (xl, xh) = unsafe {
                (
                    _mm512_loadu_ps(x.as_ptr().add(b * PACK)),
                    _mm512_loadu_ps(x.as_ptr().add(b * PACK + ENTRIES)),
                )
            };
            let at = start + b * step;
            for k in 0..R {
                // SAFETY: row r + k's block-b entries [at + 16k, + 16) lie inside `packed`.
                let v = unsafe { _mm512_loadu_si512(packed.as_ptr().add(at + k * ENTRIES).cast()) };
                let wl = _mm512_castsi512_ps(_mm512_slli_epi32::<16>(v));
                let wh = _mm512_castsi512_ps(_mm512_and_si512(v, high));
                lo_acc[k] = _mm512_fmadd_ps(wl, xl, lo_acc[k]);
                hi_acc[k] = _mm512_fmadd_ps(wh, xh, hi_acc[k]);
            }
        }
        for k in 0..R {
            let sum = _mm512_reduce_add_ps(_mm512_add_ps(lo_acc[k], hi_acc[k]));
            y[r + k] = d.bias[r + k] + sum + unpacked_tail(d, x, r + k);
        }
    }

    /// `y ← b + Σᵢ xᵢ·W[:, i]` for a column-packed bfloat16 layer: up to four 32-output blocks
    /// (eight accumulators) per pass over the inputs; outputs past the last block by rows.
    ///
    /// # Safety
    /// The CPU must support AVX-512F; `packed`, `x`, `y` must match `d`'s shape.
    #[target_feature(enable = "avx512f,avx2,fma")]
    pub(super) unsafe fn dense_packed_columns_avx512(
        packed: &[u32],
        d: &Dense32,
        x: &[f32],
        y: &mut [f32],
    ) {
        let (n, m) = (d.inputs, d.outputs);
        let blocks = m / PACK;
        assert!(packed.len() == n * blocks * ENTRIES);
        assert!(x.len() == n && y.len() == m && d.bias.len() == m);
        let mut b = 0;
        while b < blocks {
            let count = (blocks - b).min(4);
            // SAFETY: output blocks b .. b + count exist; the shapes were checked above.
            unsafe {
                match count {
                    1 => column_blocks_avx512::<1>(packed, d, x, y, b),
                    2 => column_blocks_avx512::<2>(packed, d, x, y, b),
                    3 => column_blocks_avx512::<3>(packed, d, x, y, b),
                    _ => column_blocks_avx512::<4>(packed, d, x, y, b),
                }
            }
            b += count;
        }
        let start = blocks * PACK;
        for ((y, row), &bias) in y[start..]
            .iter_mut()
            .zip(d.weight[start * n..].chunks_exact(n))
            .zip(&d.bias[start..])
        {
            *y = bias + super::dot_fma(row, x);
        }
    }

    /// Output blocks `b .. b + V` of [`dense_packed_columns_avx512`].
    ///
    /// # Safety
    /// AVX-512F; the blocks exist and the shapes match.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn column_blocks_avx512<const V: usize>(
        packed: &[u32],
        d: &Dense32,
        x: &[f32],
        y: &mut [f32],
        b: usize,
    ) {
        let stride = d.outputs / PACK * ENTRIES;
        let high = _mm512_set1_epi32(0xFFFF_0000u32 as i32);
        // The caller guarantees outputs 32(b + v) .. 32(b + v) + 32 exist (bias and `y`), and input
        // i's entries [i·stride + 16(b + v), + 16) lie inside `packed`.
        // SAFETY: bias[32(b + v) .. + 16] exists (see above).
        let mut lo_acc: [__m512; V] = std::array::from_fn(|v| unsafe {
            _mm512_loadu_ps(d.bias.as_ptr().add((b + v) * PACK))
        });
        // SAFETY: bias[32(b + v) + 16 .. + 16] exists (see above).
        let mut hi_acc: [__m512; V] = std::array::from_fn(|v| unsafe {
            _mm512_loadu_ps(d.bias.as_ptr().add((b + v) * PACK + ENTRIES))
        });
        for (i, &xi) in x.iter().enumerate() {
            let xb = _mm512_set1_ps(xi);
            let at = i * stride + b * ENTRIES;
            for v in 0..V {
                // SAFETY: input i's entries for block b + v lie inside `packed` (see above).
                let w = unsafe { _mm512_loadu_si512(packed.as_ptr().add(at + v * ENTRIES).cast()) };
                let wl = _mm512_castsi512_ps(_mm512_slli_epi32::<16>(w));
                let wh = _mm512_castsi512_ps(_mm512_and_si512(w, high));
                lo_acc[v] = _mm512_fmadd_ps(wl, xb, lo_acc[v]);
                hi_acc[v] = _mm512_fmadd_ps(wh, xb, hi_acc[v]);
            }
        }
        for v in 0..V {
            // SAFETY: y[32(b + v) .. + 32] exists (see above).
            unsafe {
                _mm512_storeu_ps(y.as_mut_ptr().add((b + v) * PACK), lo_acc[v]);
                _mm512_storeu_ps(y.as_mut_ptr().add((b + v) * PACK + ENTRIES), hi_acc[v]);
            }
        }
    }

    /// `y ← W·x + b` for a packed bfloat16 layer, half a 32-column block per step.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA; `packed`, `x`, `y` must match `d`'s shape.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn dense_packed_avx2(packed: &[u32], d: &Dense32, x: &[f32], y: &mut [f32]) {
        check_packed(packed, d, x, y);
        for (r, whole_group) in row_blocks(d) {
            // SAFETY: the rows exist (`row_blocks`); the shapes were checked above.
            unsafe {
                if whole_group {
                    packed_rows_avx2::<ROW_GROUP>(packed, d, x, y, r)
                } else {
                    packed_rows_avx2::<1>(packed, d, x, y, r)
                }
            }
        }
    }

    /// Rows `r .. r + R` of [`dense_packed_avx2`].
    ///
    /// # Safety
    /// AVX2 + FMA; rows `r .. r + R` exist and the shapes match.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn packed_rows_avx2<const R: usize>(
        packed: &[u32],
        d: &Dense32,
        x: &[f32],
        y: &mut [f32],
        r: usize,
    ) {
        let blocks = d.inputs / PACK;
        let (start, step) = row_stream(d, r);
        let high = _mm256_set1_epi32(0xFFFF_0000u32 as i32);
        let mut lo_acc = [_mm256_setzero_ps(); R];
        let mut hi_acc = [_mm256_setzero_ps(); R];
        for b in 0..blocks {
            let at = start + b * step;
            for q in 0..2 {
                // Entries 8q .. 8q + 8 of the block: columns 32b + 8q (low) and 32b + 16 + 8q (high).
                // SAFETY: as in `packed_rows_avx512`, for half a block.
                let (xl, xh) = unsafe {
                    (
                        _mm256_loadu_ps(x.as_ptr().add(b * PACK + 8 * q)),
                        _mm256_loadu_ps(x.as_ptr().add(b * PACK + ENTRIES + 8 * q)),
                    )
                };
                for k in 0..R {
                    let entry = at + k * ENTRIES + 8 * q;
                    // SAFETY: row r + k's half-block entries [entry, + 8) lie inside `packed`.
                    let v = unsafe { _mm256_loadu_si256(packed.as_ptr().add(entry).cast()) };
                    let wl = _mm256_castsi256_ps(_mm256_slli_epi32::<16>(v));
                    let wh = _mm256_castsi256_ps(_mm256_and_si256(v, high));
                    lo_acc[k] = _mm256_fmadd_ps(wl, xl, lo_acc[k]);
                    hi_acc[k] = _mm256_fmadd_ps(wh, xh, hi_acc[k]);
                }
            }
        }
        for k in 0..R {
            let mut lanes = [0.0f32; 8];
            // SAFETY: `lanes` holds 8 f32.
            unsafe { _mm256_storeu_ps(lanes.as_mut_ptr(), _mm256_add_ps(lo_acc[k], hi_acc[k])) };
            y[r + k] = d.bias[r + k] + lanes.iter().sum::<f32>() + unpacked_tail(d, x, r + k);
        }
    }

    /// Panics unless `packed`, `x`, `y` fit `d` (the kernels' unchecked loads rely on it).
    fn check_packed(packed: &[u32], d: &Dense32, x: &[f32], y: &mut [f32]) {
        let blocks = d.inputs / PACK;
        assert!(packed.len() == d.outputs * blocks * PACK / 2);
        assert!(x.len() == d.inputs && y.len() == d.outputs && d.bias.len() == d.outputs);
    }

    /// Row `row`'s columns past the last packed block, from the f32 weights.
    fn unpacked_tail(d: &Dense32, x: &[f32], row: usize) -> f32 {
        let n = d.inputs;
        let start = n / PACK * PACK;
        let w = &d.weight[row * n + start..(row + 1) * n];
        w.iter().zip(&x[start..]).map(|(w, x)| w * x).sum()
    }
}

/// [`dot`] with fused multiply-adds (inlined into the AVX2 + FMA path only: without the `fma`
/// target feature `mul_add` is a library call).
#[inline(always)]
fn dot_fma(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f32 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] = x[k].mul_add(y[k], acc[k]);
        }
    }
    acc.iter().sum::<f32>() + tail
}

/// Dot product with eight independent accumulators (so the loop vectorises without reassociating
/// a single sum).
#[inline(always)]
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f32 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    acc.iter().sum::<f32>() + tail
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Arch;
    use nn::{ForwardCache, Matrix, Mode};

    #[test]
    fn folded_network_matches_nn_infer() {
        // Hidden widths below, at and past one 32-column packed block (plus a tail).
        for spec in [
            "2x40-relu-bn-dropout",
            "3x17-tanh-bn",
            "1x9-tanh-dropout",
            "3x70-relu",
        ] {
            let arch: Arch = spec.parse().unwrap();
            let mut mlp = Mlp::new(&arch.mlp_spec(13, 5, 0.3), 4).unwrap();
            // Move the batch-norm running statistics (and dropout counters) away from their init.
            let x: Vec<f32> = (0..64 * 13)
                .map(|i| ((i * 37 % 101) as f32 / 50.0) - 1.0)
                .collect();
            let x = Matrix::from_vec(64, 13, x).unwrap();
            let mut cache = ForwardCache::default();
            for _ in 0..5 {
                mlp.forward(&x, Mode::Train, &mut cache);
            }
            for layer in mlp.layers_mut() {
                if let Layer::BatchNorm(b) = layer {
                    b.gamma
                        .as_mut_slice()
                        .iter_mut()
                        .enumerate()
                        .for_each(|(i, g)| *g = 0.5 + i as f32 * 0.05);
                    b.beta
                        .as_mut_slice()
                        .iter_mut()
                        .enumerate()
                        .for_each(|(i, g)| *g = 0.1 - i as f32 * 0.01);
                }
            }
            let standardizer = Standardizer {
                mean: (0..13).map(|i| i as f32 * 0.3 - 2.0).collect(),
                std: (0..13).map(|i| 0.5 + i as f32 * 0.2).collect(),
            };
            let folded = FoldedMlp::new(&mlp, &standardizer).unwrap();
            let (mut a, mut b) = (
                vec![0.0; folded.scratch_len()],
                vec![0.0; folded.scratch_len()],
            );
            assert_eq!(
                folded
                    .layers
                    .iter()
                    .filter(|d| matches!(d.packed, Packing::Columns(_)))
                    .count(),
                usize::from(arch.units > 13),
                "{spec}: only a widening first layer is packed by columns"
            );
            let mut out = [0.0f32; 5];
            for r in 0..8 {
                let raw: Vec<f32> = x.row(r).iter().map(|v| v * 3.0 + 1.0).collect();
                folded.forward(&raw, &mut out, &mut a, &mut b);
                let mut z = Matrix::from_vec(1, 13, raw.clone()).unwrap();
                standardizer.apply(&mut z);
                let reference = mlp.infer(&z, &mut cache).row(0).to_vec();
                // Every instruction-set path this CPU has multiplies by the same rounded weights.
                let mut paths = vec![[0.0f32; 5]];
                folded.forward_with(&raw, &mut paths[0], &mut a, &mut b, |d, x, y| {
                    dense_rows(d, x, y, dot)
                });
                #[cfg(target_arch = "x86_64")]
                for isa in [Isa::Avx2, Isa::Avx512] {
                    let supported = match isa {
                        Isa::Avx512 => detect_isa() == Isa::Avx512,
                        _ => detect_isa() != Isa::Portable,
                    };
                    if supported {
                        let mut o = [0.0f32; 5];
                        FoldedMlp {
                            isa,
                            ..folded.clone()
                        }
                        .forward(&raw, &mut o, &mut a, &mut b);
                        paths.push(o);
                    }
                }
                for (j, (&p, &q)) in out.iter().zip(&reference).enumerate() {
                    // bfloat16 rounding of the hidden weights: relative ≤ 2⁻⁹ each.
                    let tol = 5e-3 * (1.0 + q.abs());
                    assert!((p - q).abs() <= tol, "{spec}: {p} vs {q}");
                    for path in &paths {
                        let tol = 1e-5 * (1.0 + q.abs());
                        assert!(
                            (path[j] - p).abs() <= tol,
                            "{spec}: path {} vs {p}",
                            path[j]
                        );
                    }
                }
            }
        }
    }
}
