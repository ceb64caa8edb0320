//! Design sweeps: the outputs of many designs at once, per point or over a grid.
//!
//! A sweep starts from a base [`DesignValues`] (file units) and varies some of its
//! numeric keys, given as structure-of-arrays columns (one slice per key, one entry
//! per point: [`evaluate_points`]) or as the 1-D axes of an outer-product grid in C
//! order ([`evaluate_grid`]). Every point gets the [`OUTPUTS`] and a `valid` flag.
//!
//! Per point the model is the reduced axial system (eq. 33/34), in closed form:
//! - ξ, γ, u from the pack's diagonal (the corrected eqs. 25–27 for L leaves and n
//!   stacks, `d2 = L E Jy/l`, `d3 = L G J/l + Σyᵢ² 12 E Jy/l³`, `d5 = 12 L E Jx/l³`,
//!   `d6 = L E A/l`, `Σyᵢ² = h² L (L² − 1)/12`): `ξ = n(d2 s² + d3 c² + r²(d5 c² + d6 s²))`,
//!   `γ = n r (d5 − d6) s c`, `u = n(d5 s² + d6 c²)`, s = sin β, c = cos β (tested
//!   against [`Design::stiffness`]);
//! - the axial natural frequencies and steady state as in [`AxialSystem`] (tested
//!   against the general solve in `response`), the track ellipse as in
//!   [`crate::track::Ellipse::from_displacement`] and the throw number as in
//!   [`crate::track::hop`].
//!
//! For every design the (θz, z) block of K and N decouples from the other four
//! coordinates and the drive acts only on it, so these numbers equal the full 6-DOF
//! ones of [`crate::analyze`] (to round-off; tested).
//!
//! A point whose values [`Design::from_values`] would reject (a negative thickness, a
//! fractional count, a non-finite value, …) or whose outputs overflow gets NaN outputs
//! and `valid = false`; it never aborts the sweep.
//!
//! **Speed.** Points run in parallel (rayon; on the calling thread when the pool has
//! one thread) over contiguous jobs of [`JOB`] points,
//! and inside a job in blocks of [`LANES`] points whose arithmetic is branch-free and
//! free of library calls (the elementary functions are the polynomial ones of
//! [`fastmath`]), so the compiler vectorises it; the validity checks are arithmetic
//! too, a flaw per lane that the blocks add up (`flaw`, `Bounds`). The block code is
//! compiled for AVX2 and AVX-512 as well and chosen at run time. Nothing is allocated
//! per point. A grid
//! evaluates the spring pack — ξ, γ, u (the leaf's torsion series, the incline's sine
//! and cosine, the checks of the spring keys) — once per combination of its spring
//! axes, the inertia and the natural frequencies once per combination of those and the
//! bowl-inertia axes, never per frequency or drive value (along a frequency axis, the
//! part of the response that does not depend on the frequency once per run); the
//! track angle's trigonometry once per value of its axis.

// The kernels index several lane arrays with one lane index: the form the vectoriser wants.
#![allow(clippy::needless_range_loop)]

use crate::design::{index, Design, DesignValues, Kind, Value, DEFAULT_VALUES, KEYS, N_KEYS};
use crate::error::{Result, VbfError};
use crate::numeric::{fastmath, power_of_two_scale};
use crate::response::AxialSystem;
use crate::track::STANDARD_GRAVITY;
use rayon::prelude::*;
use std::f64::consts::PI;
use std::ops::{Add, BitAnd, Div, Mul, Neg, Sub};

pub mod full;

/// One output of a sweep.
#[derive(Debug, Clone, Copy)]
pub struct Output {
    pub name: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
}

pub const N_OUTPUTS: usize = 14;

/// The outputs, in this order in every kernel.
pub const OUTPUTS: [Output; N_OUTPUTS] = [
    Output { name: "xi", unit: "N·m/rad", description: "ξ = K33, torsional stiffness about the bowl axis" },
    Output { name: "gamma", unit: "N/rad", description: "γ = K36, coupling of rotation about and translation along the axis" },
    Output { name: "u", unit: "N/m", description: "u = K66, axial stiffness" },
    Output { name: "axial_low_hz", unit: "Hz", description: "lower natural frequency of the axial (θz, z) system" },
    Output { name: "axial_high_hz", unit: "Hz", description: "higher natural frequency of the axial (θz, z) system" },
    Output { name: "theta_amplitude", unit: "rad", description: "A1, amplitude of the rotation θz" },
    Output { name: "theta_phase", unit: "rad", description: "φ1, phase of θz (0 when θz is 0)" },
    Output { name: "z_amplitude", unit: "m", description: "A2, amplitude of the axial motion z" },
    Output { name: "z_phase", unit: "rad", description: "φ2, phase of z (0 when z is 0)" },
    Output { name: "phase_difference", unit: "rad", description: "φ2 − φ1 in (−π, π]" },
    Output { name: "semi_major", unit: "m", description: "a, semi-major axis of the track ellipse" },
    Output { name: "semi_minor", unit: "m", description: "b, semi-minor axis of the track ellipse" },
    Output { name: "tilt_deg", unit: "deg", description: "tilt of the major axis from the horizontal tangent" },
    Output { name: "throw_number", unit: "", description: "Γ, peak normal acceleration over the normal part of gravity" },
];

/// Index of an output by name.
pub fn output_index(name: &str) -> Result<usize> {
    OUTPUTS.iter().position(|o| o.name == name).ok_or_else(|| VbfError::UnknownKey {
        key: name.to_string(),
        valid: OUTPUTS.iter().map(|o| o.name.to_string()).collect(),
    })
}

/// Whether a key can vary in a sweep: every numeric key (not the choice
/// `springs.leaf.torsion`).
pub fn is_sweepable(key: usize) -> bool {
    key < N_KEYS && !matches!(KEYS[key].kind, Kind::Choice(_))
}

/// Whether no output of a sweep depends on the key: the optional `[part]` table, which
/// only part motion uses, and the track's height, which moves the track only through
/// rocking, which the symmetric model has none of. Swept, such a key only decides
/// whether a point is valid (checked per point as the design file's checks do).
pub fn is_passive(key: usize) -> bool {
    key == index::TRACK_HEIGHT || matches!(KEYS[key].default, crate::design::Default::Optional(_))
}

/// The names of the keys a sweep can vary, in file order.
pub fn sweepable_keys() -> Vec<&'static str> {
    (0..N_KEYS).filter(|&i| is_sweepable(i)).map(|i| KEYS[i].name).collect()
}

/// Whether ξ, γ, u depend on the key (the `springs.*` keys).
pub fn is_spring_key(key: usize) -> bool {
    (index::SPRING_COUNT..=index::TORSION).contains(&key)
}

/// Where a kernel writes: one optional slice per output (in [`OUTPUTS`] order) and the
/// optional `valid` flags, all of the sweep's length. Outputs left `None` are not written.
pub struct Outputs<'a> {
    pub values: [Option<&'a mut [f64]>; N_OUTPUTS],
    pub valid: Option<&'a mut [bool]>,
}

impl<'a> Outputs<'a> {
    pub fn none() -> Outputs<'a> {
        Outputs { values: std::array::from_fn(|_| None), valid: None }
    }

    /// The common length of the given slices (`None` when none is given).
    pub(crate) fn len(&self) -> Result<Option<usize>> {
        let mut n: Option<usize> = None;
        let lengths = self.values.iter().enumerate().filter_map(|(i, o)| o.as_ref().map(|s| (OUTPUTS[i].name, s.len())));
        for (name, len) in lengths.chain(self.valid.as_ref().map(|v| ("valid", v.len()))) {
            match n {
                Some(m) if m != len => return Err(VbfError::shape(name, format!("has length {len}, other outputs {m}"))),
                _ => n = Some(len),
            }
        }
        Ok(n)
    }

    /// Splits into consecutive pieces of `size` points (the last may be shorter).
    pub(crate) fn split(self, n: usize, size: usize) -> Vec<Outputs<'a>> {
        let pieces = n.div_ceil(size);
        let mut jobs: Vec<Outputs<'a>> = (0..pieces).map(|_| Outputs::none()).collect();
        for (o, slot) in self.values.into_iter().enumerate() {
            if let Some(s) = slot {
                for (job, piece) in jobs.iter_mut().zip(s.chunks_mut(size)) {
                    job.values[o] = Some(piece);
                }
            }
        }
        if let Some(v) = self.valid {
            for (job, piece) in jobs.iter_mut().zip(v.chunks_mut(size)) {
                job.valid = Some(piece);
            }
        }
        jobs
    }
}

/// Points per rayon task.
pub const JOB: usize = 8192;
/// Points per vectorised block.
pub const LANES: usize = 8;

type Lane = [f64; LANES];

/// Checks shared by both kernels: sweepable, distinct keys.
fn check_keys(what: &str, keys: impl Iterator<Item = usize>) -> Result<()> {
    let mut seen = [false; N_KEYS];
    for k in keys {
        if k >= N_KEYS || !is_sweepable(k) {
            let valid = sweepable_keys().iter().map(|s| s.to_string()).collect();
            let key = if k < N_KEYS { KEYS[k].name.to_string() } else { format!("#{k}") };
            return Err(VbfError::UnknownKey { key: format!("{key} (as a {what})"), valid });
        }
        if seen[k] {
            return Err(VbfError::shape(KEYS[k].name, format!("is given as a {what} twice")));
        }
        seen[k] = true;
    }
    Ok(())
}

/// Whether the keys the kernels do not evaluate are valid: the torsion choice, and the
/// passive keys ([`is_passive`]) unless some of them vary (then checked per point):
/// [`Design::from_values`] on them with every other key at the (valid) built-in default.
fn fixed_keys_valid(base: &DesignValues, passive_vary: bool) -> bool {
    let mut v = DEFAULT_VALUES;
    for i in (0..N_KEYS).filter(|&i| !is_sweepable(i) || (is_passive(i) && !passive_vary)) {
        v.0[i] = base.0[i];
    }
    Design::from_values(&v).is_ok()
}

/// Whether the passive keys of a point are valid: those of `base` with the point's
/// `values` (key, value) over them, read as a design file's would be (the `[part]`
/// table's defaults filled in once it is given, [`DesignValues::from_pairs`]) and
/// checked ([`Design::from_values`]); a non-finite value is invalid. About 1 µs: only
/// sweeps of these keys pay it, which no output depends on.
fn passive_valid(base: &DesignValues, values: impl Iterator<Item = (usize, f64)>) -> bool {
    let mut given: [Option<f64>; N_KEYS] = std::array::from_fn(|i| Some(base.0[i]).filter(|v| is_passive(i) && !v.is_nan()));
    for (k, v) in values {
        if !v.is_finite() {
            return false;
        }
        given[k] = Some(v);
    }
    let pairs = (0..N_KEYS).filter(|&i| !matches!(KEYS[i].kind, Kind::Choice(_))).filter_map(|i| {
        let value = if is_passive(i) { given[i]? } else { DEFAULT_VALUES.0[i] };
        Some((KEYS[i].name, Value::Number(value)))
    });
    DesignValues::from_pairs(pairs).and_then(|v| Design::from_values(&v)).is_ok()
}

/// Marks the points `start..start + len` of a job invalid (NaN outputs, `valid` false)
/// where `invalid(point)` says so.
fn mark_invalid(out: &mut Outputs<'_>, start: usize, len: usize, invalid: impl Fn(usize) -> bool) {
    for i in 0..len {
        if invalid(start + i) {
            for slot in out.values.iter_mut().flatten() {
                slot[i] = f64::NAN;
            }
            if let Some(v) = &mut out.valid {
                v[i] = false;
            }
        }
    }
}

// ------------------------------------------------------------------ per point kernel

/// The outputs of every point of `columns` (key index, values in file units; all of
/// the same length n), the other keys as in `base`. `out` slices must have length n.
pub fn evaluate_points(base: &DesignValues, columns: &[(usize, &[f64])], out: Outputs<'_>) -> Result<()> {
    check_keys("column", columns.iter().map(|c| c.0))?;
    let Some(n) = out.len()? else { return Ok(()) };
    for &(k, c) in columns {
        if c.len() != n {
            return Err(VbfError::shape(KEYS[k].name, format!("has {} points, the outputs {n}", c.len())));
        }
    }
    // The passive keys enter no output: the kernel does not read them, and they are
    // checked per point afterwards.
    let (passive, columns): (Vec<_>, Vec<_>) = columns.iter().partition(|c| is_passive(c.0));
    let columns = columns.as_slice();
    let torsion = Torsion::of(base);
    let fixed_ok = fixed_keys_valid(base, !passive.is_empty());
    let job = points_per_job(n);
    let jobs = out.split(n, job);
    let features = Features::detect();
    run_jobs(jobs, |j, mut out| {
        let start = j * job;
        let len = job.min(n - start);
        features.run(PointsJob { base, columns, torsion, fixed_ok, start, len, out: &mut out });
        if !passive.is_empty() {
            mark_invalid(&mut out, start, len, |i| !passive_valid(base, passive.iter().map(|&(k, c)| (k, c[i]))));
        }
    });
    Ok(())
}

/// Runs `run(j, job)` for every job: in the rayon pool, or on the calling thread when
/// the pool has one thread or there is one job. Handing such work to a pool worker and
/// waiting for it gains no parallelism but costs the hand-over both ways, and (likely)
/// the worker's core has none of the inputs the caller has just written in its cache:
/// on one thread a call of `vbf.sweep` took 112–140 → 62–78 µs at 10³ points and
/// 434–536 → 354–389 µs at 10⁴ (the development VM, best of 3000 calls, three runs
/// each, alternated). With more threads the caller stays out: taking part beside the
/// pool's threads (rayon's `in_place_scope`, jobs handed out by a shared counter) was
/// 5–25 % slower at 10⁵ points on two threads.
fn run_jobs<T: Send>(jobs: Vec<T>, run: impl Fn(usize, T) + Sync) {
    if rayon::current_num_threads() <= 1 || jobs.len() <= 1 {
        for (j, job) in jobs.into_iter().enumerate() {
            run(j, job);
        }
    } else {
        jobs.into_par_iter().enumerate().for_each(|(j, job)| run(j, job));
    }
}

/// Points per task of the per-point kernel: [`JOB`], or fewer for small sweeps so that
/// every thread gets several tasks (10⁴ points in jobs of 8192 would leave one of two
/// cores mostly idle); a multiple of [`LANES`], at least 512.
fn points_per_job(n: usize) -> usize {
    let per_thread = n.div_ceil(4 * rayon::current_num_threads().max(1));
    per_thread.div_ceil(LANES).saturating_mul(LANES).clamp(512, JOB)
}

/// Points per task of the grid kernel: at most [`JOB`], and as many tasks of equal size
/// (a multiple of [`LANES`], at least 512) for each thread, so that no thread is left
/// with a last task when the others are done. A chunk of 2·10⁵ points had been 24 tasks
/// of 8192 and one of 3392: on two threads one finished 3392 points after the other
/// (the kernel example, two threads: +0.5 to +2.5 %, alternated builds).
fn grid_job_points(n: usize) -> usize {
    let threads = rayon::current_num_threads().max(1);
    let jobs = n.div_ceil(JOB).div_ceil(threads) * threads;
    n.div_ceil(jobs).div_ceil(LANES).saturating_mul(LANES).max(512)
}

/// Advances the grid position `idx` over the axes before `upto` by one point, last of
/// them fastest (an odometer), and returns the table row moved with it.
#[inline(always)]
fn odometer_step(idx: &mut [usize], mut row: usize, axes: &[(usize, &[f64])], stride: &[usize], upto: usize) -> usize {
    for p in (0..upto).rev() {
        idx[p] += 1;
        row += stride[p];
        if idx[p] < axes[p].1.len() {
            break;
        }
        row -= idx[p] * stride[p];
        idx[p] = 0;
    }
    row
}

/// The multi-index of point `i` of the outer product of `axes` (C order).
fn multi_index(mut i: usize, axes: &[(usize, &[f64])]) -> [usize; MAX_AXES] {
    let mut idx = [0; MAX_AXES];
    for p in (0..axes.len()).rev() {
        let l = axes[p].1.len();
        idx[p] = i % l;
        i /= l;
    }
    idx
}

/// One job of the per-point kernel: points `start..start + len`.
struct PointsJob<'j, 'o> {
    base: &'j DesignValues,
    columns: &'j [(usize, &'j [f64])],
    torsion: Torsion,
    fixed_ok: bool,
    start: usize,
    len: usize,
    out: &'j mut Outputs<'o>,
}

impl Job for PointsJob<'_, '_> {
    #[inline(always)]
    fn run<T: LaneGroup>(self) {
        let PointsJob { base, columns, torsion, fixed_ok, start, len, out } = self;
        // Every key as a lane of equal values; the varying ones are overwritten per block.
        let mut keys: [Lane; N_KEYS] = std::array::from_fn(|k| [base.0[k]; LANES]);
        let mut done = 0;
        while done < len {
            let m = LANES.min(len - done);
            for &(k, c) in columns {
                copy_lanes(&mut keys[k], &c[start + done..start + done + m]);
            }
            let axial = axial_block::<T>(&keys, torsion, fixed_ok);
            let trig = trig_block(&keys[index::TRACK_ANGLE_DEG]);
            write_block(&response_block::<T>(&axial, &trig, &keys), out, done, m);
            done += m;
        }
    }
}

/// The first `src.len()` (≤ LANES) lanes from `src`: a move when the block is full (a
/// copy of runtime length would be a call to memcpy).
#[inline(always)]
fn copy_lanes(dst: &mut Lane, src: &[f64]) {
    if let Ok(full) = <&Lane>::try_from(src) {
        *dst = *full;
    } else {
        dst[..src.len()].copy_from_slice(src);
    }
}

/// Writes the first `m` lanes of a block's results at `at`.
#[inline(always)]
fn write_block(r: &ResultBlock, out: &mut Outputs<'_>, at: usize, m: usize) {
    for (o, slot) in out.values.iter_mut().enumerate() {
        if let Some(dst) = slot {
            store_lanes(&mut dst[at..at + m], &r.values[o]);
        }
    }
    if let Some(dst) = &mut out.valid {
        store_lanes(&mut dst[at..at + m], &r.ok);
    }
}

/// Points a grid job's results gather in before they are written out.
const TILE: usize = 64;

/// A grid job's results, gathered tile by tile in the cache and then written output by
/// output: one store stream at a time instead of fifteen interleaved ones, which the
/// memory system serves worse. Measured on the development VM (chunks of 2·10⁵ points,
/// 14 outputs): 10–28 % more points per second than writing each block's results
/// straight out; tiles of 32–64 points did best, 128 and 256 no better. The tile keeps
/// the blocks as the kernel returns them and writes them out with fixed-size stores
/// ([`store_lanes`]): 14 % faster again than regrouping them by output on the way in
/// and copying each output's run with memcpy. The per-point kernel, whose 20 input
/// streams weigh as much, is slower with tiles (−30 %) and writes block by block
/// ([`write_block`]). The next tile's lines are prefetched as each block is computed
/// ([`prefetch_outputs`]).
struct TileWriter {
    /// The tile's blocks as the kernel computed them: all whole but the job's last.
    blocks: [ResultBlock; TILE / LANES],
    /// Where in the job's outputs the tile starts, and how many points it holds.
    at: usize,
    len: usize,
}

impl TileWriter {
    #[inline(always)]
    fn new() -> TileWriter {
        const EMPTY: ResultBlock = ResultBlock { values: [[0.0; LANES]; N_OUTPUTS], ok: [false; LANES] };
        TileWriter { blocks: [EMPTY; TILE / LANES], at: 0, len: 0 }
    }

    /// The next block's place, the tile written out first when full.
    #[inline(always)]
    fn slot(&mut self, out: &mut Outputs<'_>) -> &mut ResultBlock {
        if self.len == TILE {
            self.flush(out);
        }
        let b = self.len / LANES;
        // The lines of the next tile's block b, requested while this tile is computed.
        prefetch_outputs(out, self.at + TILE + b * LANES);
        &mut self.blocks[b]
    }

    /// Writes the gathered points to the outputs given, output by output.
    #[inline(always)]
    fn flush(&mut self, out: &mut Outputs<'_>) {
        let (at, len) = (self.at, self.len);
        let blocks = &self.blocks[..len.div_ceil(LANES)];
        // Block b's points in the outputs.
        let span = |b: usize| at + b * LANES..at + len.min((b + 1) * LANES);
        for (o, slot) in out.values.iter_mut().enumerate() {
            if let Some(dst) = slot {
                for (b, r) in blocks.iter().enumerate() {
                    store_lanes(&mut dst[span(b)], &r.values[o]);
                }
            }
        }
        if let Some(dst) = &mut out.valid {
            for (b, r) in blocks.iter().enumerate() {
                store_lanes(&mut dst[span(b)], &r.ok);
            }
        }
        self.at += len;
        self.len = 0;
    }
}

/// Asks for the cache line of point `at` in every output (where there is one), so that
/// it arrives before it is written. A block of one output spans one line or two (eight
/// values, not aligned on lines), so asking for each block's first point brings every
/// line of a run of blocks.
///
/// Why: a tile's flush is 7 KB of stores to lines not in the cache; each one waits for
/// its line from memory, the store buffer fills, and the arithmetic stalls behind it.
/// With the next tile's lines requested block by block during this tile's arithmetic,
/// the grid kernel (the example's 10⁷-point grid, all 14 outputs, alternated builds on
/// the EPYC) went from 8.9e7 to 9.5e7 points/s on two threads and 4.7e7 to 5.0e7 on one
/// (earlier rounds +2 to +14 % and +7 to +18 %); requesting them 2, 4 or 8 tiles ahead,
/// or with write intent (`prefetchw`), did no better. The per-point kernel, whose
/// blocks go straight out, lost 4–9 % with it, 16 to 256 points ahead.
#[inline(always)]
fn prefetch_outputs(out: &Outputs<'_>, at: usize) {
    #[cfg(target_arch = "x86_64")]
    for dst in out.values.iter().flatten() {
        if at < dst.len() {
            // SAFETY: `at` is in bounds, and a prefetch neither faults nor changes memory.
            unsafe { std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(dst.as_ptr().add(at).cast()) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (out, at);
}

/// The first `dst.len()` (≤ LANES) lanes of `src` into `dst`: a fixed-size store when
/// the block is whole. Written as one copy of `dst.len()` values, the compiler made
/// it a call to memcpy for whole blocks too: 15 calls of 64 bytes per block, 15 % of
/// the per-point kernel's time (one thread: 1.95e7 → 2.3e7 points/s without them).
#[inline(always)]
fn store_lanes<T: Copy>(dst: &mut [T], src: &[T; LANES]) {
    match <&mut [T; LANES]>::try_from(&mut *dst) {
        Ok(whole) => *whole = *src,
        Err(_) => store_partial_lanes(dst, src),
    }
}

#[cold]
#[inline(never)]
fn store_partial_lanes<T: Copy>(dst: &mut [T], src: &[T; LANES]) {
    dst.copy_from_slice(&src[..dst.len()]);
}

// ------------------------------------------------------------------ grid kernel

/// Whether the axial system (ξ, γ, u, the inertia and the natural frequencies) depends
/// on the key: the `springs.*` and the bowl's inertia keys.
fn is_axial_key(key: usize) -> bool {
    is_spring_key(key) || (index::MASS..=index::COM_HEIGHT).contains(&key)
}

/// The outputs over the outer product of `axes` (key index, 1-D values in file units),
/// in C order (the last axis varies fastest); the other keys as in `base`. `out` slices
/// must have the product of the axes' lengths.
///
/// The axial system (the spring pack, the inertia, the natural frequencies) is
/// evaluated once per combination of the spring and bowl-inertia axes, the track
/// angle's sine and cosine once per value of its axis; each point then only solves its
/// steady state and traces its ellipse.
pub fn evaluate_grid(base: &DesignValues, axes: &[(usize, &[f64])], out: Outputs<'_>) -> Result<()> {
    check_keys("grid axis", axes.iter().map(|a| a.0))?;
    let mut n: usize = 1;
    for &(k, a) in axes {
        if a.is_empty() {
            return Err(VbfError::shape(KEYS[k].name, "is an empty axis"));
        }
        n = n.checked_mul(a.len()).ok_or_else(|| VbfError::shape(KEYS[k].name, "the grid has more points than fit in memory"))?;
    }
    match out.len()? {
        None => return Ok(()),
        Some(m) if m != n => return Err(VbfError::shape("outputs", format!("have {m} points, the grid {n}"))),
        Some(_) => {}
    }
    let torsion = Torsion::of(base);
    let passive = PassiveTable::new(base, axes);
    let fixed_ok = fixed_keys_valid(base, passive.is_some());
    let table = AxialTable::new(base, axes, torsion, fixed_ok, n);
    let plan = GridPlan::new(base, axes, &table);
    let features = Features::detect();
    let size = grid_job_points(n);
    let jobs = out.split(n, size);
    run_jobs(jobs, |j, mut out| {
        let start = j * size;
        let len = size.min(n - start);
        features.run(GridJob { base, plan: &plan, table: &table, start, len, out: &mut out });
        if let Some(passive) = &passive {
            mark_invalid(&mut out, start, len, |i| !passive.valid(i));
        }
    });
    Ok(())
}

/// The validity of every combination of a grid's passive axes ([`is_passive`]), C order.
struct PassiveTable {
    /// Per axis of the grid, its length and its stride among the passive axes (0 for others).
    axes: Vec<(usize, usize)>,
    valid: Vec<bool>,
}

impl PassiveTable {
    /// None when no axis is passive.
    fn new(base: &DesignValues, axes: &[(usize, &[f64])]) -> Option<PassiveTable> {
        let positions: Vec<usize> = (0..axes.len()).filter(|&p| is_passive(axes[p].0)).collect();
        if positions.is_empty() {
            return None;
        }
        let combinations: usize = positions.iter().map(|&p| axes[p].1.len()).product();
        let valid = (0..combinations)
            .map(|c| {
                let mut rest = c;
                let values: Vec<(usize, f64)> = positions
                    .iter()
                    .rev()
                    .map(|&p| {
                        let (k, a) = axes[p];
                        let v = a[rest % a.len()];
                        rest /= a.len();
                        (k, v)
                    })
                    .collect();
                passive_valid(base, values.into_iter())
            })
            .collect();
        let mut strides = vec![(1, 0); axes.len()];
        let mut stride = 1;
        for p in (0..axes.len()).rev() {
            let len = axes[p].1.len();
            strides[p] = (len, if positions.contains(&p) { stride } else { 0 });
            if positions.contains(&p) {
                stride *= len;
            }
        }
        Some(PassiveTable { axes: strides, valid })
    }

    /// Whether the grid's point `i` (C order) has valid passive keys.
    fn valid(&self, mut i: usize) -> bool {
        let mut c = 0;
        for &(len, stride) in self.axes.iter().rev() {
            c += (i % len) * stride;
            i /= len;
        }
        self.valid[c]
    }
}

/// The spring packs for every combination of the grid's spring axes, and how the
/// points find the axial system of their combination of spring and inertia axes (C
/// order), each of those shared by a block's worth of points or more: see [`Rows`].
struct AxialTable {
    /// Positions in `axes` of the spring and inertia axes, of the inertia axes, and of
    /// the spring axes.
    positions: Vec<usize>,
    inertia_positions: Vec<usize>,
    spring_positions: Vec<usize>,
    /// Per grid axis, its stride among the spring axes (0 for the others).
    pack_strides: Vec<usize>,
    /// None when no spring pack is shared by two points (a grid of spring axes alone):
    /// the jobs compute them per block, along the last axis in runs of whole blocks
    /// (such a 10⁶-point grid, two threads: 2.9e7 → 3.6–3.8e7 points/s, the per-point
    /// kernel on the same points 4.1e7), and there is no axial table either.
    springs: Option<Vec<SpringRow>>,
    torsion: Torsion,
    fixed_ok: bool,
    /// The axial system per row: see [`Rows`].
    rows: Rows,
    /// Per axis of `positions`, its stride among the spring packs (0 for an inertia
    /// axis), and the positions in `positions` of the inertia axes: how a row finds its
    /// spring pack and inertia keys.
    row_pack_strides: Vec<usize>,
    row_inertia_axes: Vec<usize>,
}

/// Where a grid's points find their axial system (ξ, γ, u, the inertia, the natural
/// frequencies), one row per combination of the spring and inertia axes.
enum Rows {
    /// No rows: the grid has fewer than [`LANES`] points per row. A grid of spring and
    /// inertia axes alone (a design swept at the mains frequency, say) would have a
    /// table as large as itself, new memory that its jobs would only read back row by
    /// row; they compute the axial system per block from the spring packs instead.
    /// A 10⁶-point grid of thickness × length × leaf count × mass into reused buffers
    /// (two threads, AMD EPYC): 1.2e7 → 3.7–4.0e7 points/s, where it had been 3× slower
    /// than the per-point kernel on the same points (3.3–3.9e7).
    None,
    /// One table for the whole grid, built before the jobs: where some other axis comes
    /// before a spring or inertia axis, a job's points come back to rows it has left.
    Shared(Vec<AxialRow>),
    /// Built by each job for itself: where the spring and inertia axes come first (the
    /// drive axes after them, as in most grids), a job's points visit consecutive rows,
    /// each once, and the job builds those. No table is built on the calling thread
    /// while the pool's threads wait (2000 rows, 31–42 µs of a 2·10⁵-point chunk's
    /// 1.5–2 ms), and the rows are in the cache when read. The kernel example (10⁷-point
    /// grid, chunks of 2·10⁵ points, alternated builds): two threads +3.4–5.5 % at 100
    /// frequencies a row (9.6–9.8 → 10.2e7 points/s), +4.3 % at 200, +4.6 % at 50,
    /// +6.5 % at 25; one thread +1.5 %.
    PerJob,
}

impl AxialTable {
    fn has_rows(&self) -> bool {
        !matches!(self.rows, Rows::None)
    }

    /// Rows `first..=last` of the grid with these axes (a job's, for [`Rows::PerJob`]).
    #[inline(always)]
    fn build_rows<T: LaneGroup>(&self, base: &DesignValues, axes: &[(usize, &[f64])], first: usize, last: usize) -> Vec<AxialRow> {
        let mut rows = vec![AxialRow::default(); last - first + 1];
        self.fill_rows::<T>(base, axes, first, &mut rows);
        rows
    }

    /// Rows `start..start + rows.len()` of the grid with these axes, from the spring
    /// packs (none without them: then there are no rows either).
    #[inline(always)]
    fn fill_rows<T: LaneGroup>(&self, base: &DesignValues, axes: &[(usize, &[f64])], start: usize, rows: &mut [AxialRow]) {
        if let Some(springs) = &self.springs {
            let table_axes: Vec<(usize, &[f64])> = self.positions.iter().map(|&p| axes[p]).collect();
            let (pack_strides, inertia_axes) = (&self.row_pack_strides[..], &self.row_inertia_axes[..]);
            TableJob { base, table_axes: &table_axes, pack_strides, inertia_axes, springs, start, rows }.run::<T>();
        }
    }
}

/// Rows `start..start + rows.len()` of a shared axial table ([`AxialTable::fill_rows`]).
struct RowsJob<'j> {
    table: &'j AxialTable,
    base: &'j DesignValues,
    axes: &'j [(usize, &'j [f64])],
    start: usize,
    rows: &'j mut [AxialRow],
}

impl Job for RowsJob<'_> {
    #[inline(always)]
    fn run<T: LaneGroup>(self) {
        self.table.fill_rows::<T>(self.base, self.axes, self.start, self.rows);
    }
}

/// One row of an [`AxialTable`].
#[derive(Debug, Clone, Copy, Default)]
struct AxialRow {
    xi: f64,
    gamma: f64,
    u: f64,
    f_low: f64,
    f_high: f64,
    n11: f64,
    m: f64,
    flaw: f64,
}

/// The spring pack of one combination of the spring axes: ξ, γ, u and the flaw of the
/// spring keys (see [`flaw`]).
#[derive(Debug, Clone, Copy, Default)]
struct SpringRow {
    xi: f64,
    gamma: f64,
    u: f64,
    flaw: f64,
}

/// For each axis of `positions`, its length and its stride among the spring axes
/// (None for an inertia axis), and the number of spring packs.
fn spring_strides(axes: &[(usize, &[f64])], positions: &[usize]) -> (Vec<usize>, Vec<Option<usize>>, usize) {
    let lens: Vec<usize> = positions.iter().map(|&p| axes[p].1.len()).collect();
    let mut strides = vec![None; positions.len()];
    let mut stride = 1;
    for (q, &p) in positions.iter().enumerate().rev() {
        if is_spring_key(axes[p].0) {
            strides[q] = Some(stride);
            stride *= lens[q];
        }
    }
    (lens, strides, stride)
}

impl AxialTable {
    /// The spring packs once per combination of the spring axes (not again for every
    /// mass or inertia value), then the axial system per combination of all of them,
    /// here or in the jobs ([`Rows`]).
    fn new(base: &DesignValues, axes: &[(usize, &[f64])], torsion: Torsion, fixed_ok: bool, points: usize) -> AxialTable {
        let positions: Vec<usize> = (0..axes.len()).filter(|&p| is_axial_key(axes[p].0)).collect();
        let (lens, strides, packs) = spring_strides(axes, &positions);
        let features = Features::detect();
        let spring_positions: Vec<usize> = (0..positions.len()).filter(|&q| strides[q].is_some()).map(|q| positions[q]).collect();
        let springs = (points / packs >= 2).then(|| {
            let mut springs = vec![SpringRow::default(); packs];
            let spring_axes: Vec<(usize, &[f64])> = spring_positions.iter().map(|&p| axes[p]).collect();
            run_jobs(springs.chunks_mut(JOB).collect(), |j, rows| {
                features.run(SpringTableJob { base, spring_axes: &spring_axes, torsion, fixed_ok, start: j * JOB, rows });
            });
            springs
        });
        let inertia_axes: Vec<usize> = (0..positions.len()).filter(|&q| strides[q].is_none()).collect();
        let pack_strides: Vec<usize> = strides.iter().map(|s| s.unwrap_or(0)).collect();
        let mut grid_pack_strides = vec![0; axes.len()];
        for (q, &p) in positions.iter().enumerate() {
            grid_pack_strides[p] = pack_strides[q];
        }
        let inertia_positions: Vec<usize> = inertia_axes.iter().map(|&q| positions[q]).collect();
        // At most the grid's size, which the caller has allocated outputs for.
        let size: usize = lens.iter().product();
        // Whether the rows come first: every axis before the last spring or inertia axis
        // is one of them, or of length 1.
        let rows_first = positions.last().is_none_or(|&last| (0..last).all(|p| is_axial_key(axes[p].0) || axes[p].1.len() == 1));
        let shares_rows = springs.is_some() && points / size >= LANES;
        let mut table = AxialTable {
            positions,
            inertia_positions,
            spring_positions,
            pack_strides: grid_pack_strides,
            springs,
            torsion,
            fixed_ok,
            rows: Rows::None,
            row_pack_strides: pack_strides,
            row_inertia_axes: inertia_axes,
        };
        if shares_rows && rows_first {
            table.rows = Rows::PerJob;
        } else if shares_rows {
            let mut rows = vec![AxialRow::default(); size];
            run_jobs(rows.chunks_mut(JOB).collect(), |j, rows| features.run(RowsJob { table: &table, base, axes, start: j * JOB, rows }));
            table.rows = Rows::Shared(rows);
        }
        table
    }
}

/// Rows `start..start + rows.len()` of the spring packs over `spring_axes` (key, values),
/// C order.
struct SpringTableJob<'j> {
    base: &'j DesignValues,
    spring_axes: &'j [(usize, &'j [f64])],
    torsion: Torsion,
    fixed_ok: bool,
    start: usize,
    rows: &'j mut [SpringRow],
}

impl Job for SpringTableJob<'_> {
    #[inline(always)]
    fn run<T: LaneGroup>(self) {
        let SpringTableJob { base, spring_axes, torsion, fixed_ok, start, rows } = self;
        let mut keys: [Lane; N_KEYS] = std::array::from_fn(|k| [base.0[k]; LANES]);
        // The combination's multi-index, last axis fastest: divided out for the first
        // row, then stepped (not an integer division per axis and row).
        let mut idx = multi_index(start, spring_axes);
        let d = spring_axes.len();
        let mut done = 0;
        while done < rows.len() {
            let m = LANES.min(rows.len() - done);
            for lane in 0..m {
                for (q, &(k, a)) in spring_axes.iter().enumerate() {
                    keys[k][lane] = a[idx[q]];
                }
                odometer_step(&mut idx, 0, spring_axes, &[0; MAX_AXES], d);
            }
            let s = spring_block::<T>(&keys, torsion, fixed_ok);
            for lane in 0..m {
                rows[done + lane] = SpringRow { xi: s.xi[lane], gamma: s.gamma[lane], u: s.u[lane], flaw: s.flaw[lane] };
            }
            done += m;
        }
    }
}

/// Rows `start..start + rows.len()` of an axial table over `table_axes` (key, values;
/// C order), from its spring packs: `pack_strides` per axis (0 for the inertia axes,
/// whose positions `inertia_axes` lists).
struct TableJob<'j> {
    base: &'j DesignValues,
    table_axes: &'j [(usize, &'j [f64])],
    pack_strides: &'j [usize],
    inertia_axes: &'j [usize],
    springs: &'j [SpringRow],
    start: usize,
    rows: &'j mut [AxialRow],
}

impl Job for TableJob<'_> {
    #[inline(always)]
    fn run<T: LaneGroup>(self) {
        let TableJob { base, table_axes, pack_strides, inertia_axes, springs, start, rows } = self;
        let mut keys: [Lane; N_KEYS] = std::array::from_fn(|k| [base.0[k]; LANES]);
        let mut s = SpringBlock::default();
        // The combination's multi-index, last axis fastest (divided out for the first
        // row, then stepped): the spring axes pick the spring pack, the inertia axes
        // their keys.
        let mut idx = multi_index(start, table_axes);
        let d = table_axes.len();
        let mut pack: usize = (0..d).map(|q| idx[q] * pack_strides[q]).sum();
        let mut done = 0;
        while done < rows.len() {
            let m = LANES.min(rows.len() - done);
            for lane in 0..m {
                for &q in inertia_axes {
                    let (k, a) = table_axes[q];
                    keys[k][lane] = a[idx[q]];
                }
                let r = springs[pack];
                pack = odometer_step(&mut idx, pack, table_axes, pack_strides, d);
                (s.xi[lane], s.gamma[lane], s.u[lane], s.flaw[lane]) = (r.xi, r.gamma, r.u, r.flaw);
            }
            let a = axial_from_springs(&s, &keys);
            for lane in 0..m {
                rows[done + lane] = AxialRow {
                    xi: a.xi[lane],
                    gamma: a.gamma[lane],
                    u: a.u[lane],
                    f_low: a.f_low[lane],
                    f_high: a.f_high[lane],
                    n11: a.n11[lane],
                    m: a.m[lane],
                    flaw: a.flaw[lane],
                };
            }
            done += m;
        }
    }
}

/// How a grid's points find their inputs: per axis its stride in the axial table (0
/// when not an axial axis); the track angle's trigonometry per value of its axis (or
/// of the base); the positions of the remaining (drive and track radius) axes.
struct GridPlan<'a> {
    axes: &'a [(usize, &'a [f64])],
    table_stride: Vec<usize>,
    /// Position of the track-angle axis, and its trigonometry per value.
    angle_axis: Option<usize>,
    angle: Vec<TrigRow>,
    drive_axes: Vec<usize>,
}

#[derive(Debug, Clone, Copy, Default)]
struct TrigRow {
    st: f64,
    ct: f64,
    inv_gct: f64,
    flaw: f64,
}

impl<'a> GridPlan<'a> {
    /// The track angle's trigonometry at the grid position `idx`.
    #[inline(always)]
    fn trig(&self, idx: &[usize]) -> TrigRow {
        self.angle[self.angle_axis.map_or(0, |p| idx[p])]
    }

    fn new(base: &DesignValues, axes: &'a [(usize, &'a [f64])], table: &AxialTable) -> GridPlan<'a> {
        // A point's row: in the axial table, or without one in the spring packs (with
        // neither, no row: 0 throughout).
        let mut table_stride = vec![0; axes.len()];
        if table.has_rows() {
            let mut stride = 1;
            for &p in table.positions.iter().rev() {
                table_stride[p] = stride;
                stride *= axes[p].1.len();
            }
        } else if table.springs.is_some() {
            table_stride.clone_from(&table.pack_strides);
        }
        let angle_axis = (0..axes.len()).find(|&p| axes[p].0 == index::TRACK_ANGLE_DEG);
        let values: &[f64] = match angle_axis {
            Some(p) => axes[p].1,
            None => std::slice::from_ref(&base.0[index::TRACK_ANGLE_DEG]),
        };
        let angle = values
            .chunks(LANES)
            .flat_map(|c| {
                let mut lane = [0.0; LANES];
                lane[..c.len()].copy_from_slice(c);
                let t = trig_block(&lane);
                (0..c.len()).map(move |j| TrigRow { st: t.st[j], ct: t.ct[j], inv_gct: t.inv_gct[j], flaw: t.flaw[j] })
            })
            .collect();
        let drive_axes = (0..axes.len()).filter(|&p| !is_axial_key(axes[p].0) && Some(p) != angle_axis).collect();
        GridPlan { axes, table_stride, angle_axis, angle, drive_axes }
    }
}

/// The most axes a grid can have: one per key.
const MAX_AXES: usize = N_KEYS;

/// Points `start..start + len` of a grid.
struct GridJob<'j, 'o> {
    base: &'j DesignValues,
    plan: &'j GridPlan<'j>,
    table: &'j AxialTable,
    start: usize,
    len: usize,
    out: &'j mut Outputs<'o>,
}

impl Job for GridJob<'_, '_> {
    #[inline(always)]
    fn run<T: LaneGroup>(self) {
        let GridJob { base, plan, table, start, len, out } = self;
        let axes = plan.axes;
        let d = axes.len();
        // Multi-index of the first point, and its row in the axial table.
        let mut idx = multi_index(start, axes);
        let row_of = |idx: &[usize; MAX_AXES]| -> usize { (0..d).map(|p| idx[p] * plan.table_stride[p]).sum() };
        let mut row = row_of(&idx);
        // The drive keys as lanes; those on an axis are overwritten per point.
        let mut keys: [Lane; N_KEYS] = std::array::from_fn(|k| [base.0[k]; LANES]);
        let mut axial = AxialBlock::default();
        let mut trig = TrigBlock::default();
        // The rows this job visits, from `row_base` on (its own when it builds them).
        let own_rows;
        let (rows, row_base) = match &table.rows {
            Rows::None => (None, 0),
            Rows::Shared(rows) => (Some(&rows[..]), 0),
            Rows::PerJob => {
                own_rows = table.build_rows::<T>(base, axes, row, row_of(&multi_index(start + len - 1, axes)));
                (Some(&own_rows[..]), row)
            }
        };
        // Without an axial table, the spring packs and the inertia keys of the block.
        let mut springs = SpringBlock::default();
        // The common case: the last axis is a drive axis, so along it the table row and
        // the trigonometry stay the same and the drive values are consecutive.
        let last = d.saturating_sub(1);
        let last_is_drive = d > 0 && plan.drive_axes.last() == Some(&last);
        // Spring axes alone (no tables), the last one a spring axis: along it only that
        // key changes, and its values are consecutive.
        let last_is_spring = d > 0 && table.springs.is_none() && table.spring_positions.last() == Some(&last);
        let mut tile = TileWriter::new();
        let mut done = 0;
        while done < len {
            let m = LANES.min(len - done);
            // A run of whole blocks along the last axis, when along it only that key
            // changes: a drive axis over a table's row (a whole block along the last
            // axis always has a table: its rows are shared by that axis's length of
            // points, LANES or more), or a spring axis of a grid of spring axes alone,
            // whose spring packs are then computed per block, as per point. Every other
            // key, the table row and the trigonometry are those of the run's start.
            let drive_run = last_is_drive && rows.is_some();
            if (drive_run || last_is_spring) && m == LANES && idx[last] + LANES <= axes[last].1.len() {
                if let (true, Some(rows)) = (drive_run, rows) {
                    let r = rows[row - row_base];
                    axial = AxialBlock {
                        xi: [r.xi; LANES],
                        gamma: [r.gamma; LANES],
                        u: [r.u; LANES],
                        f_low: [r.f_low; LANES],
                        f_high: [r.f_high; LANES],
                        n11: [r.n11; LANES],
                        m: [r.m; LANES],
                        flaw: [r.flaw; LANES],
                    };
                }
                trig = TrigBlock::splat(plan.trig(&idx));
                for p in 0..last {
                    let (k, a) = axes[p];
                    keys[k] = [a[idx[p]]; LANES];
                }
                let (k, a) = axes[last];
                // Along a frequency axis all but the frequency is the run's: the half of
                // the response that does not depend on it is computed once for the run.
                let drive = (drive_run && k == index::FREQUENCY_HZ).then(|| drive_block(&axial, &trig, &keys));
                while done + LANES <= len && idx[last] + LANES <= a.len() {
                    copy_lanes(&mut keys[k], &a[idx[last]..idx[last] + LANES]);
                    match &drive {
                        Some(drive) => steady_state_into::<T, true>(&axial, drive, &trig, &keys[k], tile.slot(out)),
                        None => {
                            if !drive_run {
                                axial = axial_block::<T>(&keys, table.torsion, table.fixed_ok);
                            }
                            response_block_into::<T>(&axial, &trig, &keys, tile.slot(out));
                        }
                    }
                    tile.len += LANES;
                    idx[last] += LANES;
                    done += LANES;
                }
                if idx[last] == a.len() {
                    // Carry into the axes before the last (its row stride is 0).
                    idx[last] = 0;
                    row = odometer_step(&mut idx, row, axes, &plan.table_stride, last);
                }
                continue;
            }
            for lane in 0..m {
                match rows {
                    Some(rows) => {
                        let r = rows[row - row_base];
                        axial.xi[lane] = r.xi;
                        axial.gamma[lane] = r.gamma;
                        axial.u[lane] = r.u;
                        axial.f_low[lane] = r.f_low;
                        axial.f_high[lane] = r.f_high;
                        axial.n11[lane] = r.n11;
                        axial.m[lane] = r.m;
                        axial.flaw[lane] = r.flaw;
                    }
                    None => {
                        match &table.springs {
                            Some(packs) => {
                                let r = packs[row];
                                (springs.xi[lane], springs.gamma[lane], springs.u[lane], springs.flaw[lane]) = (r.xi, r.gamma, r.u, r.flaw);
                            }
                            None => {
                                for &p in &table.spring_positions {
                                    let (k, a) = axes[p];
                                    keys[k][lane] = a[idx[p]];
                                }
                            }
                        }
                        for &p in &table.inertia_positions {
                            let (k, a) = axes[p];
                            keys[k][lane] = a[idx[p]];
                        }
                    }
                }
                let t = plan.trig(&idx);
                trig.st[lane] = t.st;
                trig.ct[lane] = t.ct;
                trig.inv_gct[lane] = t.inv_gct;
                trig.flaw[lane] = t.flaw;
                for &p in &plan.drive_axes {
                    let (k, a) = axes[p];
                    keys[k][lane] = a[idx[p]];
                }
                row = odometer_step(&mut idx, row, axes, &plan.table_stride, d);
            }
            if rows.is_none() {
                axial = match table.springs {
                    Some(_) => axial_from_springs(&springs, &keys),
                    None => axial_block::<T>(&keys, table.torsion, table.fixed_ok),
                };
            }
            response_block_into::<T>(&axial, &trig, &keys, tile.slot(out));
            tile.len += m;
            done += m;
        }
        tile.flush(out);
    }
}

// ------------------------------------------------------------------ the model, per block

#[derive(Debug, Clone, Copy, PartialEq)]
enum Torsion {
    SaintVenant,
    Polar,
    /// Not a valid choice: every point is invalid (the fixed-key check says so).
    Invalid,
}

impl Torsion {
    fn of(base: &DesignValues) -> Torsion {
        match base.0[index::TORSION] {
            0.0 => Torsion::SaintVenant,
            1.0 => Torsion::Polar,
            _ => Torsion::Invalid,
        }
    }
}

#[derive(Default)]
struct SpringBlock {
    xi: Lane,
    gamma: Lane,
    u: Lane,
    flaw: Lane,
}

/// Whether a lane is valid, as a number, its flaw: zero (of either sign) where it is,
/// NaN or a positive number where it is not (this function gives NaN; [`Bounds::flaw`]
/// may give a count's fractional part). The flaws of everything a point depends on
/// (its spring, bowl, track and drive keys, its outputs) combine by addition, and as
/// none is negative the point is valid exactly where their sum is zero: one test per
/// point, at the end. A boolean mask per check, combined per block and packed into
/// and out of the blocks' `[bool; LANES]`, had cost the per-point kernel more
/// instructions than all its arithmetic but the response's (see [`Bounds`]).
#[inline(always)]
fn flaw(ok: bool) -> f64 {
    if ok { 0.0 } else { f64::NAN }
}

/// The checks of [`Design::from_values`] on a block's keys, folded into one test and
/// a [`flaw`]: `least` gathers quantities that are all positive exactly when the
/// checks hold, by their least; `zeros` sums x·0 for every value that must be finite
/// (±0 for a finite x, NaN for ±∞ and NaN) and the counts' fractional parts. Every
/// value that enters `least` enters `zeros` too, so a NaN that the least skips is
/// caught there. Tested against the library's checks on every pair and triple of
/// awkward values (`bounds_equal_the_checks_they_fold`).
///
/// Measured (the kernel example, AMD EPYC, alternated builds, best of 6): a test per
/// check and a mask per block took 820 of the per-point kernel's 3050 instructions
/// per block of 8 points (the code without any checks: 2230); with `Bounds` and flaws,
/// 2540. The per-point kernel at 10⁶ points 2.85 → 3.30e7 points/s on two threads
/// (+16 %), 1.49 → 1.63e7 on one; the benchmark's grid +3–4 % on two threads, +8 % on
/// one (benches/README.md, eighth pass).
#[derive(Clone, Copy)]
struct Bounds<T> {
    least: T,
    zeros: T,
}

impl<T: LaneGroup> Bounds<T> {
    /// No check yet (the tests start here; the kernels start from [`Bounds::of_positive`]).
    #[cfg(test)]
    fn new() -> Bounds<T> {
        Bounds { least: T::splat(f64::INFINITY), zeros: T::splat(0.0) }
    }

    /// The checks that `x` is positive and finite: `Bounds::new().positive(x)` without
    /// its comparison with ∞, which the compiler keeps (x < ∞ becomes x ≠ ∞: a compare
    /// and a blend).
    #[inline(always)]
    fn of_positive(x: T) -> Bounds<T> {
        Bounds { least: x, zeros: x * T::splat(0.0) }
    }

    /// `x` must be positive (`x > 0`) and finite: [`crate::error::require_positive`].
    #[inline(always)]
    fn positive(self, x: T) -> Bounds<T> {
        Bounds { least: x.lesser(self.least), zeros: self.finite(x).zeros }
    }

    /// `x` must be finite.
    #[inline(always)]
    fn finite(self, x: T) -> Bounds<T> {
        // x·0 + zeros in one instruction (x·0 is exact, so fused or not it is the same).
        Bounds { least: self.least, zeros: x.mul_add(T::splat(0.0), self.zeros) }
    }

    /// `x` must be an integer from `minimum` to 1e6: [`crate::error::require_count`].
    /// For an integer x, x ≥ minimum is x − minimum + 1 > 0 and x ≤ 1e6 is
    /// 1e6 + 1 − x > 0 (exact: small integers); x is an integer when x − trunc x is 0,
    /// which is NaN for ±∞ and NaN and never negative for a positive x, so that in
    /// `zeros` it cannot cancel another count's (a negative x fails `least`).
    #[inline(always)]
    fn count(self, x: T, minimum: f64) -> Bounds<T> {
        let least = (x - T::splat(minimum - 1.0)).lesser((T::splat(1.0e6 + 1.0) - x).lesser(self.least));
        Bounds { least, zeros: self.zeros + (x - x.map(f64::trunc)) }
    }

    /// The flaw of the lanes (see [`flaw`]): zero where every check holds, else NaN or,
    /// where only a count is not an integer, its fractional part (positive: the count
    /// passed `least`).
    #[inline(always)]
    fn flaw(self) -> T {
        self.zeros + T::select(self.least.test(|x| x > 0.0), T::splat(0.0), T::splat(f64::NAN))
    }
}

/// Mirrors the angle check of [`Design::from_values`] (|x| < 90 is false for NaN and ±∞).
#[inline(always)]
fn angle_ok(degrees: f64) -> bool {
    degrees.abs() < 90.0
}

/// ξ, γ, u of each lane from the spring keys (file units), and the keys' flaw.
#[inline(always)]
fn spring_block<T: LaneGroup>(keys: &[Lane; N_KEYS], torsion: Torsion, fixed_ok: bool) -> SpringBlock {
    use index::*;
    let mut s = SpringBlock::default();
    let flaw_of_fixed = flaw(fixed_ok);
    for j in 0..LANES / T::WIDTH {
        let at = |k: usize| T::gather(&keys[k], j);
        let n = at(SPRING_COUNT);
        let r = at(SPRING_RADIUS);
        let incline = at(INCLINE_DEG);
        let (l, v, w) = (at(LEAF_LENGTH), at(LEAF_THICKNESS), at(LEAF_WIDTH));
        let (leaves, h) = (at(LEAF_COUNT), at(LEAF_SPACING));
        let (e, g) = (at(YOUNGS_MODULUS), at(SHEAR_MODULUS));
        // The checks of `Design::from_values`. a − b > 0 is a > b exactly (the difference
        // of two finite numbers is 0 only when they are equal); 90° − |β| > 0 is false
        // for NaN and ±∞.
        let flaw = Bounds::of_positive(r)
            .count(n, 2.0)
            .positive(T::splat(90.0) - incline.map(f64::abs))
            .positive(l)
            .positive(v)
            .positive(w)
            .positive(e)
            .positive(g)
            .count(leaves, 1.0)
            .positive(h)
            .flaw();
        // v ≤ w and v ≤ h (both finite: checked above), and the keys that do not vary.
        let order = (w - v).lesser(h - v);
        let flaw = flaw + T::select(order.test(|x| x >= 0.0), T::splat(flaw_of_fixed), T::splat(f64::NAN));
        // Divisions are the slow part of a vector unit: by constants and by l once.
        let twelfth = T::splat(1.0 / 12.0);
        let area = v * w;
        let jx = v * v * v * w * twelfth;
        let jy = v * w * w * w * twelfth;
        let jt = match torsion {
            Torsion::Polar => v * w * v.mul_add(v, w * w) * twelfth,
            _ => T::saint_venant_torsion_constant(v, w),
        };
        let inv_l = T::splat(1.0) / l;
        let inv_l3 = inv_l * inv_l * inv_l;
        let sum_y2 = h * h * leaves * (leaves * leaves - T::splat(1.0)) * twelfth;
        let d2 = leaves * e * jy * inv_l;
        let d3 = (leaves * g * jt).mul_add(inv_l, sum_y2 * T::splat(12.0) * e * jy * inv_l3);
        let d5 = leaves * T::splat(12.0) * e * jx * inv_l3;
        let d6 = leaves * e * area * inv_l;
        let (sb, cb) = (incline * T::splat(PI / 180.0)).sin_cos_small();
        let (s2, c2) = (sb * sb, cb * cb);
        let xi = n * d2.mul_add(s2, d3.mul_add(c2, r * r * d5.mul_add(c2, d6 * s2)));
        let gamma = n * r * (d5 - d6) * sb * cb;
        let u = n * d5.mul_add(s2, d6 * c2);
        xi.scatter(&mut s.xi, j);
        gamma.scatter(&mut s.gamma, j);
        u.scatter(&mut s.u, j);
        flaw.scatter(&mut s.flaw, j);
    }
    s
}

/// The axial system of each lane: stiffness, inertia `diag(n11, m)` with `n11 = m k²`,
/// natural frequencies, and whether the spring and bowl keys are valid.
#[derive(Default)]
struct AxialBlock {
    xi: Lane,
    gamma: Lane,
    u: Lane,
    f_low: Lane,
    f_high: Lane,
    n11: Lane,
    m: Lane,
    flaw: Lane,
}

#[inline(always)]
fn axial_block<T: LaneGroup>(keys: &[Lane; N_KEYS], torsion: Torsion, fixed_ok: bool) -> AxialBlock {
    axial_from_springs(&spring_block::<T>(keys, torsion, fixed_ok), keys)
}

/// [`axial_block`] from the spring packs, the bowl's inertia keys from `keys`.
#[inline(always)]
fn axial_from_springs(s: &SpringBlock, keys: &[Lane; N_KEYS]) -> AxialBlock {
    use index::*;
    let mut a = AxialBlock::default();
    for j in 0..LANES {
        let (xi, gamma, u) = (s.xi[j], s.gamma[j], s.u[j]);
        let (m, k, k1, cz) = (keys[MASS][j], keys[RADIUS_OF_GYRATION][j], keys[RADIUS_OF_GYRATION_TILT][j], keys[COM_HEIGHT][j]);
        // Natural frequencies as in AxialSystem: det(K − λN) = aλ² − bλ + c, N = diag(m k², m).
        let n11 = m * k * k;
        let aq = n11 * m;
        let bq = xi.mul_add(m, u * n11);
        let c = xi.mul_add(u, -(gamma * gamma));
        let disc = bq.mul_add(bq, -4.0 * aq * c).max(0.0).sqrt();
        let high = (bq + disc) / (2.0 * aq);
        let low = c / (aq * high);
        let (f_low, f_high) = (low.sqrt() * (0.5 / PI), high.sqrt() * (0.5 / PI));
        a.xi[j] = xi;
        a.gamma[j] = gamma;
        a.u[j] = u;
        a.f_low[j] = f_low;
        a.f_high[j] = f_high;
        a.n11[j] = n11;
        a.m[j] = m;
        // The bowl's keys (k1 > |cz| as k1 − |cz| > 0, exact as in `spring_block`, which
        // with k1 finite makes cz finite) and the five outputs above, checked here: once
        // per table row in a grid.
        let checks = Bounds::of_positive(m).positive(k).positive(k1).positive(k1 - cz.abs());
        a.flaw[j] = s.flaw[j] + checks.finite(xi).finite(gamma).finite(u).finite(f_low).finite(f_high).flaw();
    }
    a
}

/// sin θt, cos θt and 1/(g cos θt) of each lane's track angle (degrees), and whether it is valid.
#[derive(Default)]
struct TrigBlock {
    st: Lane,
    ct: Lane,
    inv_gct: Lane,
    flaw: Lane,
}

impl TrigBlock {
    /// Every lane the same row.
    #[inline(always)]
    fn splat(t: TrigRow) -> TrigBlock {
        TrigBlock { st: [t.st; LANES], ct: [t.ct; LANES], inv_gct: [t.inv_gct; LANES], flaw: [t.flaw; LANES] }
    }
}

#[inline(always)]
fn trig_block(angle_deg: &Lane) -> TrigBlock {
    let mut t = TrigBlock::default();
    for j in 0..LANES {
        let (st, ct) = fastmath::sin_cos_small(angle_deg[j] * (PI / 180.0));
        t.st[j] = st;
        t.ct[j] = ct;
        t.inv_gct[j] = 1.0 / (STANDARD_GRAVITY * ct);
        t.flaw[j] = flaw(angle_ok(angle_deg[j]));
    }
    t
}

struct ResultBlock {
    values: [Lane; N_OUTPUTS],
    ok: [bool; LANES],
}

/// The steady state, the track ellipse and the throw number of each lane (the drive
/// and track-radius keys from `keys`): [`AxialSystem::steady_state`],
/// [`crate::track::Ellipse::from_displacement`] and [`crate::track::hop`] written
/// out branch-free.
#[inline(always)]
fn response_block<T: LaneGroup>(a: &AxialBlock, t: &TrigBlock, keys: &[Lane; N_KEYS]) -> ResultBlock {
    let mut out = ResultBlock { values: [[0.0; LANES]; N_OUTPUTS], ok: [false; LANES] };
    response_block_into::<T>(a, t, keys, &mut out);
    out
}

/// [`response_block`] written into `out` (a grid's tile: no copy of the block).
#[inline(always)]
fn response_block_into<T: LaneGroup>(a: &AxialBlock, t: &TrigBlock, keys: &[Lane; N_KEYS], out: &mut ResultBlock) {
    steady_state_into::<T, false>(a, &drive_block(a, t, keys), t, &keys[index::FREQUENCY_HZ], out);
}

/// What a lane's steady state needs besides its drive frequency and its axial system,
/// from that system and the drive and track keys, and whether all of it is valid: the half of
/// [`response_block`] that does not depend on the frequency. Along a grid's frequency
/// axis it is the same for every point of a run and computed once for the run (the
/// benchmark's grid, one thread: +12–20 % with no outputs written, +6 % with all 14;
/// the per-point kernel, which computes both halves per block, unchanged).
#[derive(Default)]
struct DriveBlock {
    /// γ², and det K = ξu − γ².
    gamma_sq: Lane,
    det_k: Lane,
    /// The unit wrench (moment f1, force f2) and γ times each.
    f1: Lane,
    f2: Lane,
    gamma_f1: Lane,
    gamma_f2: Lane,
    /// u f1 − γ f2 and ξ f2 − γ f1: the imaginary parts of adj(Z) W over ων.
    p_im: Lane,
    q_im: Lane,
    damping: Lane,
    /// The drive's amplitude in units of the unit wrench.
    amplitude: Lane,
    radius: Lane,
    flaw: Lane,
}

#[inline(always)]
fn drive_block(a: &AxialBlock, t: &TrigBlock, keys: &[Lane; N_KEYS]) -> DriveBlock {
    use index::*;
    let mut d = DriveBlock::default();
    for j in 0..LANES {
        let (xi, gamma, u) = (a.xi[j], a.gamma[j], a.u[j]);
        let (radius, amplitude, pitch, nu) = (keys[TRACK_RADIUS][j], keys[AMPLITUDE][j], keys[PITCH][j], keys[DAMPING][j]);
        // The response to a unit wrench (the model is linear: the force, or for a pitch
        // past ±1 m the moment, of one unit; scaled by a power of two, exactly), scaled
        // back at the end: displacements per newton (~1/K) keep the squares of the
        // amplitudes and the ellipse's fourth powers far from overflow and underflow
        // whatever the drive (drives of 1e-75 N and 1e85 N, squared as they were, had
        // given wrong values and none, as a pitch of 1e84 m did per newton). Cheaper than
        // scaling the motion itself, which lengthened the chain each point waits on (the
        // grid kernel ran 9 % slower on one thread); this depends on the inputs alone.
        let infinite = pitch == f64::INFINITY;
        let (s, unscale) = power_of_two_scale(pitch.abs().max(1.0));
        let (f1, f2) = if infinite { (1.0, 0.0) } else { (pitch * s, s) };
        d.gamma_sq[j] = gamma * gamma;
        d.det_k[j] = xi.mul_add(u, -(gamma * gamma));
        d.f1[j] = f1;
        d.f2[j] = f2;
        d.gamma_f1[j] = gamma * f1;
        d.gamma_f2[j] = gamma * f2;
        d.p_im[j] = u.mul_add(f1, -(gamma * f2));
        d.q_im[j] = xi.mul_add(f2, -(gamma * f1));
        d.damping[j] = nu;
        d.amplitude[j] = if infinite { amplitude } else { amplitude * unscale };
        d.radius[j] = radius;
        // A pitch may be +∞ (a pure moment), not −∞ or NaN.
        let checks = Bounds::of_positive(radius).positive(amplitude).positive(nu);
        d.flaw[j] = a.flaw[j] + t.flaw[j] + checks.flaw() + flaw(pitch > f64::NEG_INFINITY);
    }
    d
}

/// |re + i·im|², the first square fused into the sum (as `num_complex`'s `norm_sqr`, with
/// one rounding fewer).
#[inline(always)]
fn norm_sqr<T: LaneGroup>(re: T, im: T) -> T {
    re.mul_add(re, im * im)
}

/// The steady state, the track ellipse and the throw number of each lane at its drive
/// frequency: the half of [`response_block`] that depends on it.
#[inline(always)]
fn steady_state_into<T: LaneGroup, const PATCH_INVALID: bool>(a: &AxialBlock, d: &DriveBlock, t: &TrigBlock, frequency_hz: &Lane, out: &mut ResultBlock) {
    for j in 0..LANES / T::WIDTH {
        let at = |l: &Lane| T::gather(l, j);
        let (xi, u, n11, m) = (at(&a.xi), at(&a.u), at(&a.n11), at(&a.m));
        let (f1, f2, radius, amplitude) = (at(&d.f1), at(&d.f2), at(&d.radius), at(&d.amplitude));
        let f = at(frequency_hz);
        // Steady state X = adj(Z) W / det Z, Z = K(1 + iων) − ω²N, N = diag(n11, m),
        // W = (f1, f2): with z11 = ξ − ω²n11, z22 = u − ω²m (the real parts of Z's
        // diagonal), det Z = z11 z22 − γ² − (ων)² det K + iων (ξ z22 + u z11 − 2γ²),
        // adj(Z) W = (z22 f1 − γ f2 + iων (u f1 − γ f2), z11 f2 − γ f1 + iων (ξ f2 − γ f1)).
        let omega = T::splat(2.0 * PI) * f;
        let wn = omega * at(&d.damping);
        let w2 = omega * omega;
        let gamma_sq = at(&d.gamma_sq);
        let z11 = (-w2).mul_add(n11, xi);
        let z22 = (-w2).mul_add(m, u);
        let det_r = (-(wn * wn)).mul_add(at(&d.det_k), z11.mul_add(z22, -gamma_sq));
        let det_i = wn * xi.mul_add(z22, u.mul_add(z11, -(gamma_sq + gamma_sq)));
        let (p_r, p_i) = (z22.mul_add(f1, -at(&d.gamma_f2)), wn * at(&d.p_im));
        let (q_r, q_i) = (z11.mul_add(f2, -at(&d.gamma_f1)), wn * at(&d.q_im));
        let inv_norm = T::splat(1.0) / norm_sqr(det_r, det_i);
        let th_r = p_r.mul_add(det_r, p_i * det_i) * inv_norm;
        let th_i = p_i.mul_add(det_r, -(p_r * det_i)) * inv_norm;
        let z_r = q_r.mul_add(det_r, q_i * det_i) * inv_norm;
        let z_i = q_i.mul_add(det_r, -(q_r * det_i)) * inv_norm;

        // The track point moves by (dy, dz) = (R θz, z).
        let (dy_r, dy_i) = (radius * th_r, radius * th_i);

        // The phase of a zero amplitude (θz with p = 0 and β = 0) is reported as 0.
        let zero = T::splat(0.0);
        let theta_amplitude = norm_sqr(th_r, th_i).sqrt() * amplitude;
        let theta_phase = T::select(theta_amplitude.test(|x| x == 0.0), zero, T::atan2(th_i, th_r));
        let szz = norm_sqr(z_r, z_i);
        let z_amplitude = szz.sqrt() * amplitude;
        let z_phase = T::select(z_amplitude.test(|x| x == 0.0), zero, T::atan2(z_i, z_r));
        let phase_difference = (z_phase - theta_phase).map(|d| {
            let d = if d > PI { d - 2.0 * PI } else { d };
            if d <= -PI { d + 2.0 * PI } else { d }
        });

        // The ellipse as the sum of two circular motions, (dy + i z)/2 turning one way and
        // (conj dy + i conj z)/2 the other: a = (r₊ + r₋)/2, b = |r₊ − r₋|/2 with r± the
        // lengths of 2·each. No division, where a and ab/a had one (the grid kernel +3 %
        // on two threads, +3–6 % on one). b is accurate to about eps of a, as ab/a was
        // (ab = |Im(conj dy z)| cancels as much in a thin ellipse): the 1e-10 of a the
        // sweep promises against `vbf.analyze`.
        let half = T::splat(0.5);
        let r_plus = norm_sqr(dy_r - z_i, dy_i + z_r).sqrt();
        let r_minus = norm_sqr(dy_r + z_i, z_r - dy_i).sqrt();
        let half_amplitude = half * amplitude;
        let semi_major = (r_plus + r_minus) * half_amplitude;
        let semi_minor = (r_plus - r_minus).map(f64::abs) * half_amplitude;
        let syy = norm_sqr(dy_r, dy_i);
        let syz = dy_r.mul_add(z_r, dy_i * z_i);
        let half_difference = half * (syy - szz);
        // ½ atan2(2 syz, syy − szz), the factors of 2 dropped (exact: atan2 reads a ratio).
        let tilt = (half * T::atan2(syz, half_difference)).map(|t| if t <= -std::f64::consts::FRAC_PI_2 { t + PI } else { t });
        // A point at rest (b is 0 with a) has no tilt.
        let moving = semi_major.test(|s| s > 0.0);
        let tilt = T::select(moving, tilt, zero);

        // Throw number: the normal n = (−sin θt, cos θt) of the track.
        let (st, ct) = (at(&t.st), at(&t.ct));
        let (n_r, n_i) = (z_r.mul_add(ct, -(dy_r * st)), z_i.mul_add(ct, -(dy_i * st)));
        let normal_amplitude = norm_sqr(n_r, n_i).sqrt() * amplitude;
        let throw_number = normal_amplitude * w2 * at(&t.inv_gct);

        let values = [
            at(&a.xi), at(&a.gamma), u, at(&a.f_low), at(&a.f_high), theta_amplitude, theta_phase, z_amplitude, z_phase,
            phase_difference, semi_major, semi_minor, tilt * T::splat(180.0 / PI), throw_number,
        ];
        // The frequency positive and finite, and the other nine outputs finite (the first
        // five: in `a.flaw`).
        let checks = values[5..].iter().fold(Bounds::of_positive(f), |b, &v| b.finite(v));
        let ok = (at(&d.flaw) + checks.flaw()).test(|z| z == 0.0);
        for (o, v) in values.into_iter().enumerate() {
            let v = if PATCH_INVALID { v } else { T::select(ok, v, T::splat(f64::NAN)) };
            v.scatter(&mut out.values[o], j);
        }
        T::scatter_mask(ok, &mut out.ok, j);
    }
    // Along a grid's run of frequencies a block's points are valid or invalid together
    // but for their frequencies (rarely invalid): their outputs are set to NaN
    // afterwards, lane by lane, instead of by a select per output (the grid on two
    // threads +0.4–11 %, +6 % in the longest of six alternated runs; one thread within
    // the noise). Random designs, 1 % of them invalid, send a block in twelve to this
    // branch: there the selects do better (the per-point kernel −3–6 % with the branch).
    if PATCH_INVALID && !out.ok.iter().all(|&ok| ok) {
        nan_where_invalid(out);
    }
}

#[cold]
#[inline(never)]
fn nan_where_invalid(out: &mut ResultBlock) {
    for (lane, &ok) in out.ok.iter().enumerate() {
        if !ok {
            for values in out.values.iter_mut() {
                values[lane] = f64::NAN;
            }
        }
    }
}

/// The lanes a block function computes at once, side by side: one (`f64`), or two
/// ([`P`]: lanes j and j + LANES/2). Every operation is the same IEEE operation on
/// each lane, so both give the same bits (`all_instruction_sets_agree_bitwise`).
///
/// Why two: with AVX2 the compiler vectorises a loop over a block's lanes four at a
/// time, and `response_block`'s loop became two iterations of some 550 instructions
/// whose chains (divisions, square roots, the polynomials of atan2) the processor
/// could not overlap with the next iteration's (its reorder window is shorter than
/// one); with two lanes per iteration each step of a chain has an independent twin
/// beside it. Measured on the development VM (AMD EPYC, Zen 3, AVX2; one thread,
/// alternated runs of `examples/sweep_kernel.rs`): the grid kernel 2.8–3.2e7 →
/// 3.4–3.7e7 points/s, the per-point kernel 1.24–1.32e7 → 1.38–1.50e7 (pairing the
/// axial system's frequencies too gained nothing). Written with `std::array::from_fn`
/// over the whole block or four lanes at a time, the compiler's code was 1.5–2.6×
/// slower. With AVX-512 one lane is right: the loop over eight lanes is one
/// iteration of 512-bit instructions, which pairs would split into 256-bit ones.
trait LaneGroup: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self> {
    type Mask: Copy + BitAnd<Output = Self::Mask>;
    /// Lanes per group.
    const WIDTH: usize;
    fn splat(x: f64) -> Self;
    /// Group `j` of a block's lanes: j, j + LANES/WIDTH, …
    fn gather(lanes: &Lane, j: usize) -> Self;
    fn scatter(self, lanes: &mut Lane, j: usize);
    fn scatter_mask(mask: Self::Mask, ok: &mut [bool; LANES], j: usize);
    fn map(self, f: impl Fn(f64) -> f64) -> Self;
    fn test(self, f: impl Fn(f64) -> bool) -> Self::Mask;
    /// `yes` where `mask` holds, `no` elsewhere.
    fn select(mask: Self::Mask, yes: Self, no: Self) -> Self;
    /// The lesser of each lane and `other`'s, `other` where either is NaN (one
    /// instruction on x86, `minpd`).
    fn lesser(self, other: Self) -> Self;

    // The elementary functions, each written out per lane in each implementation:
    // passed as functions through `zip` and `map`, the compiler's AVX2 grid kernel
    // ran at half the speed (1.7–2.0e7 points/s against 3.0–3.5e7, with masked stores
    // of the block's results), and in the grid job's larger code the torsion constant
    // stayed a call of its own compiled without FMA (a library call per multiply-add:
    // 1.7e7 against 2.9e7 points/s).
    fn sqrt(self) -> Self;
    /// self·a + b, rounded once (see [`fastmath`] on fused multiply-adds).
    fn mul_add(self, a: Self, b: Self) -> Self;
    fn atan2(y: Self, x: Self) -> Self;
    fn sin_cos_small(self) -> (Self, Self);
    fn saint_venant_torsion_constant(v: Self, w: Self) -> Self;
}

impl LaneGroup for f64 {
    type Mask = bool;
    const WIDTH: usize = 1;

    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }

    #[inline(always)]
    fn gather(lanes: &Lane, j: usize) -> f64 {
        lanes[j]
    }

    #[inline(always)]
    fn scatter(self, lanes: &mut Lane, j: usize) {
        lanes[j] = self;
    }

    #[inline(always)]
    fn scatter_mask(mask: bool, ok: &mut [bool; LANES], j: usize) {
        ok[j] = mask;
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> f64 {
        f(self)
    }

    #[inline(always)]
    fn test(self, f: impl Fn(f64) -> bool) -> bool {
        f(self)
    }

    #[inline(always)]
    fn lesser(self, other: f64) -> f64 {
        if self < other { self } else { other }
    }

    #[inline(always)]
    fn select(mask: bool, yes: f64, no: f64) -> f64 {
        if mask { yes } else { no }
    }

    #[inline(always)]
    fn mul_add(self, a: f64, b: f64) -> f64 {
        f64::mul_add(self, a, b)
    }

    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }

    #[inline(always)]
    fn atan2(y: f64, x: f64) -> f64 {
        fastmath::atan2(y, x)
    }

    #[inline(always)]
    fn sin_cos_small(self) -> (f64, f64) {
        fastmath::sin_cos_small(self)
    }

    #[inline(always)]
    fn saint_venant_torsion_constant(v: f64, w: f64) -> f64 {
        fastmath::saint_venant_torsion_constant(v, w)
    }
}

/// Two lanes of a block side by side, j and j + LANES/2 (see [`LaneGroup`]).
#[derive(Clone, Copy)]
struct P([f64; 2]);

/// A condition on a [`P`]'s two lanes.
#[derive(Clone, Copy)]
struct B([bool; 2]);

const HALF: usize = LANES / 2;

impl LaneGroup for P {
    type Mask = B;
    const WIDTH: usize = 2;

    #[inline(always)]
    fn splat(x: f64) -> P {
        P([x, x])
    }

    #[inline(always)]
    fn gather(lanes: &Lane, j: usize) -> P {
        P([lanes[j], lanes[j + HALF]])
    }

    #[inline(always)]
    fn scatter(self, lanes: &mut Lane, j: usize) {
        (lanes[j], lanes[j + HALF]) = (self.0[0], self.0[1]);
    }

    #[inline(always)]
    fn scatter_mask(mask: B, ok: &mut [bool; LANES], j: usize) {
        (ok[j], ok[j + HALF]) = (mask.0[0], mask.0[1]);
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> P {
        P([f(self.0[0]), f(self.0[1])])
    }

    #[inline(always)]
    fn test(self, f: impl Fn(f64) -> bool) -> B {
        B([f(self.0[0]), f(self.0[1])])
    }

    #[inline(always)]
    fn lesser(self, other: P) -> P {
        P([if self.0[0] < other.0[0] { self.0[0] } else { other.0[0] }, if self.0[1] < other.0[1] { self.0[1] } else { other.0[1] }])
    }

    #[inline(always)]
    fn select(mask: B, yes: P, no: P) -> P {
        P([if mask.0[0] { yes.0[0] } else { no.0[0] }, if mask.0[1] { yes.0[1] } else { no.0[1] }])
    }

    #[inline(always)]
    fn atan2(y: P, x: P) -> P {
        P([fastmath::atan2(y.0[0], x.0[0]), fastmath::atan2(y.0[1], x.0[1])])
    }

    #[inline(always)]
    fn mul_add(self, a: P, b: P) -> P {
        P([self.0[0].mul_add(a.0[0], b.0[0]), self.0[1].mul_add(a.0[1], b.0[1])])
    }

    #[inline(always)]
    fn sqrt(self) -> P {
        P([self.0[0].sqrt(), self.0[1].sqrt()])
    }

    #[inline(always)]
    fn sin_cos_small(self) -> (P, P) {
        let ((s0, c0), (s1, c1)) = (fastmath::sin_cos_small(self.0[0]), fastmath::sin_cos_small(self.0[1]));
        (P([s0, s1]), P([c0, c1]))
    }

    #[inline(always)]
    fn saint_venant_torsion_constant(v: P, w: P) -> P {
        P([fastmath::saint_venant_torsion_constant(v.0[0], w.0[0]), fastmath::saint_venant_torsion_constant(v.0[1], w.0[1])])
    }
}

impl BitAnd for B {
    type Output = B;
    #[inline(always)]
    fn bitand(self, other: B) -> B {
        B([self.0[0] & other.0[0], self.0[1] & other.0[1]])
    }
}

macro_rules! lanewise {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for P {
            type Output = P;
            #[inline(always)]
            fn $method(self, other: P) -> P {
                P([self.0[0] $op other.0[0], self.0[1] $op other.0[1]])
            }
        }
    };
}
impl Neg for P {
    type Output = P;
    #[inline(always)]
    fn neg(self) -> P {
        P([-self.0[0], -self.0[1]])
    }
}

lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

// ------------------------------------------------------------------ CPU features

/// The widest vector instructions this CPU has, detected once per kernel call.
#[derive(Debug, Clone, Copy)]
enum Features {
    #[cfg(target_arch = "x86_64")]
    Avx512,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    Baseline,
}

impl Features {
    fn detect() -> Features {
        #[cfg(target_arch = "x86_64")]
        {
            if std::env::var_os("VBF_SWEEP_BASELINE").is_none() {
                if is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("avx512dq") && is_x86_feature_detected!("avx512vl") {
                    return Features::Avx512;
                }
                if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
                    return Features::Avx2;
                }
            }
        }
        Features::Baseline
    }

    /// Runs a job compiled for these features.
    #[inline(always)]
    fn run<J: Job>(self, job: J) {
        match self {
            // SAFETY: `detect` returns these variants only after checking that this CPU
            // has the features the functions are compiled for.
            #[cfg(target_arch = "x86_64")]
            Features::Avx512 => unsafe { run_avx512(job) },
            #[cfg(target_arch = "x86_64")]
            Features::Avx2 => unsafe { run_avx2(job) },
            Features::Baseline => job.run::<f64>(),
        }
    }
}

/// A kernel's unit of work. `run` is `#[inline(always)]` in every implementation, and
/// so are the block functions it calls, so all of it is compiled into each of the
/// `run_*` functions below with their instruction sets.
trait Job {
    /// The job, its block functions computing `T`'s lanes side by side.
    fn run<T: LaneGroup>(self);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
unsafe fn run_avx512<J: Job>(job: J) {
    job.run::<f64>()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2<J: Job>(job: J) {
    job.run::<P>()
}

/// The outputs of one design computed through the general path: [`Design::from_values`],
/// the full stiffness, [`AxialSystem`] and the library's ellipse and hop. Slow; used to
/// test the kernels.
pub fn reference_point(values: &DesignValues) -> Result<[f64; N_OUTPUTS]> {
    let d = Design::from_values(values)?;
    let k = d.stiffness()?;
    let n = d.inertia()?;
    let w = d.drive_wrench()?;
    let pick = |m: &nalgebra::Matrix6<f64>| nalgebra::Matrix2::new(m[(2, 2)], m[(2, 5)], m[(5, 2)], m[(5, 5)]);
    let axial = AxialSystem { inertia: pick(&n), stiffness: pick(&k), wrench: nalgebra::Vector2::new(w[2], w[5]), damping: d.damping };
    let hz = axial.natural_frequencies_hz();
    let [theta, z] = axial.steady_state(d.drive_omega);
    let dy = theta * d.track_radius;
    let e = crate::track::Ellipse::from_displacement(dy, z);
    let hop = crate::track::hop(dy, z, d.track_angle, d.drive_omega);
    Ok([
        k[(2, 2)],
        k[(2, 5)],
        k[(5, 5)],
        hz[0],
        hz[1],
        theta.norm(),
        theta.arg(),
        z.norm(),
        z.arg(),
        crate::analysis::wrap_angle(z.arg() - theta.arg()),
        e.semi_major,
        e.semi_minor,
        e.tilt.to_degrees(),
        hop.throw_number,
    ])
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::design::DEFAULT_VALUES;

    /// A small deterministic generator (SplitMix64), so the tests need no crates.
    pub(crate) struct Rng(pub(crate) u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        pub(crate) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
        }
        pub(crate) fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
            xs[(self.next() % xs.len() as u64) as usize]
        }
    }

    /// A random physical design around the default.
    fn random_design(rng: &mut Rng) -> DesignValues {
        use index::*;
        let mut v = DEFAULT_VALUES;
        let thickness = rng.uniform(0.001, 0.008);
        let set = |v: &mut DesignValues, k: usize, x: f64| v.0[k] = x;
        set(&mut v, MASS, rng.uniform(2.0, 40.0));
        set(&mut v, RADIUS_OF_GYRATION, rng.uniform(0.05, 0.3));
        set(&mut v, RADIUS_OF_GYRATION_TILT, rng.uniform(0.06, 0.3));
        set(&mut v, COM_HEIGHT, rng.uniform(-0.05, 0.05));
        set(&mut v, TRACK_RADIUS, rng.uniform(0.05, 0.3));
        set(&mut v, TRACK_ANGLE_DEG, rng.uniform(-10.0, 10.0));
        set(&mut v, SPRING_COUNT, rng.pick(&[2.0, 3.0, 4.0, 6.0]));
        set(&mut v, SPRING_RADIUS, rng.uniform(0.05, 0.3));
        set(&mut v, INCLINE_DEG, rng.uniform(-60.0, 60.0));
        set(&mut v, LEAF_LENGTH, rng.uniform(0.05, 0.3));
        set(&mut v, LEAF_THICKNESS, thickness);
        set(&mut v, LEAF_WIDTH, rng.uniform(thickness, 0.1));
        set(&mut v, LEAF_COUNT, rng.pick(&[1.0, 2.0, 3.0, 5.0]));
        set(&mut v, LEAF_SPACING, thickness * rng.uniform(1.0, 2.0));
        set(&mut v, TORSION, rng.pick(&[0.0, 1.0]));
        set(&mut v, FREQUENCY_HZ, rng.uniform(20.0, 200.0));
        set(&mut v, AMPLITUDE, rng.uniform(10.0, 500.0));
        set(&mut v, PITCH, rng.pick(&[0.0, 0.05, -0.1, f64::INFINITY, 0.2]));
        set(&mut v, DAMPING, rng.uniform(1e-5, 1e-3));
        v
    }

    fn close(a: f64, b: f64, rtol: f64, atol: f64) -> bool {
        (a - b).abs() <= rtol * b.abs() + atol
    }

    #[test]
    fn closed_form_stiffness_equals_the_matrix_assembly() {
        let mut rng = Rng(1);
        for _ in 0..2000 {
            let v = random_design(&mut rng);
            let d = Design::from_values(&v).unwrap();
            let k = d.stiffness().unwrap();
            let keys: [Lane; N_KEYS] = std::array::from_fn(|i| [v.0[i]; LANES]);
            let s = spring_block::<f64>(&keys, Torsion::of(&v), true);
            let scale = (k[(2, 2)] * k[(5, 5)]).sqrt();
            assert_eq!(s.flaw[0], 0.0);
            assert!(close(s.xi[0], k[(2, 2)], 1e-12, 0.0), "{} {}", s.xi[0], k[(2, 2)]);
            assert!(close(s.u[0], k[(5, 5)], 1e-12, 0.0));
            assert!(close(s.gamma[0], k[(2, 5)], 1e-12, 1e-13 * scale), "{} {}", s.gamma[0], k[(2, 5)]);
        }
    }

    #[test]
    fn kernel_equals_the_analysis() {
        let mut rng = Rng(2);
        for _ in 0..500 {
            let v = random_design(&mut rng);
            let a = crate::analyze(&Design::from_values(&v).unwrap()).unwrap();
            let reference = reference_point(&v).unwrap();
            let mut got = [0.0; N_OUTPUTS];
            let mut slots: Vec<[f64; 1]> = vec![[0.0]; N_OUTPUTS];
            let mut valid = [false];
            {
                let mut out = Outputs::none();
                for (slot, s) in out.values.iter_mut().zip(slots.iter_mut()) {
                    *slot = Some(&mut s[..]);
                }
                out.valid = Some(&mut valid[..]);
                evaluate_points(&v, &[], out).unwrap();
            }
            for o in 0..N_OUTPUTS {
                got[o] = slots[o][0];
            }
            assert!(valid[0]);
            let full = [
                a.xi, a.gamma, a.u, a.axial_hz[0], a.axial_hz[1], a.response.theta_amplitude, a.response.theta_phase,
                a.response.z_amplitude, a.response.z_phase, a.response.phase_difference, a.track.semi_major,
                a.track.semi_minor, a.track.tilt.to_degrees(), a.hop.throw_number,
            ];
            let gamma_scale = (a.xi * a.u).sqrt();
            for o in 0..N_OUTPUTS {
                let (rtol, atol) = match OUTPUTS[o].name {
                    "gamma" => (1e-10, 1e-12 * gamma_scale),
                    "theta_phase" | "z_phase" | "phase_difference" => (0.0, 1e-10),
                    "tilt_deg" => (0.0, 1e-9),
                    "semi_minor" => (0.0, 1e-10 * a.track.semi_major),
                    _ => (1e-10, 0.0),
                };
                assert!(close(got[o], full[o], rtol, atol), "{}: {} vs analyze {}", OUTPUTS[o].name, got[o], full[o]);
                assert!(close(got[o], reference[o], rtol, atol), "{}: {} vs reference {}", OUTPUTS[o].name, got[o], reference[o]);
            }
        }
    }

    /// Values at and around every boundary a check draws.
    fn nasty(rng: &mut Rng, key: usize, base: f64) -> f64 {
        rng.pick(&[
            base,
            -base,
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            base * 1.5,
            base * 0.5,
            base + 0.5,
            90.0,
            -90.0,
            89.999,
            1.0,
            2.0,
            1.0e6,
            1.0e6 + 1.0,
            if key == index::LEAF_THICKNESS { 0.06 } else { 0.004 },
            0.0045,
            0.14,
            0.05,
            -0.15,
        ])
    }

    #[test]
    fn validity_mirrors_design_from_values() {
        let mut rng = Rng(3);
        let keys: Vec<usize> = (0..N_KEYS).filter(|&k| is_sweepable(k)).collect();
        let mut invalid = 0;
        for trial in 0..20_000 {
            let mut v = DEFAULT_VALUES;
            let changes = 1 + trial % 3;
            for _ in 0..changes {
                let k = rng.pick(&keys);
                v.0[k] = nasty(&mut rng, k, v.0[k]);
            }
            if trial % 7 == 0 {
                v.0[index::TORSION] = rng.pick(&[0.0, 1.0, 2.0, 0.5]);
            }
            if trial % 11 == 0 {
                v.0[index::PART_MU_STATIC] = 0.5;
                v.0[index::PART_MU_KINETIC] = rng.pick(&[0.4, 0.6]);
                v.0[index::PART_RESTITUTION] = 0.0;
                v.0[index::PART_LENGTH] = 0.01;
                v.0[index::PART_GAP] = 0.0;
            }
            let expected = Design::from_values(&v).is_ok();
            let mut valid = [false];
            let mut theta = [0.0];
            let mut out = Outputs::none();
            out.valid = Some(&mut valid[..]);
            out.values[5] = Some(&mut theta[..]);
            evaluate_points(&v, &[], out).unwrap();
            // A valid design may still overflow the arithmetic (not with these values).
            assert_eq!(valid[0], expected, "{:?}: {:?}", v, Design::from_values(&v).err());
            assert_eq!(theta[0].is_nan(), !expected);
            invalid += usize::from(!expected);
        }
        assert!(invalid > 5000 && invalid < 19_000, "{invalid}");
    }

    /// The folded checks of `Bounds` against the library's own, on every pair and
    /// triple of awkward values (what the random designs above rarely combine: NaN
    /// beside a value the least keeps, fractions of opposite signs, the edges of the
    /// ranges, subnormal numbers).
    #[test]
    fn bounds_equal_the_checks_they_fold() {
        use crate::error::{require_count, require_positive};
        let awkward = [
            0.0, -0.0, 5e-324, -5e-324, 1e-300, 0.5, -0.5, 1.0, -1.0, 1.5, -1.5, 2.0, 2.5, 3.0,
            999_999.5, 1.0e6, 1.0e6 + 1.0, 1e300, f64::MAX, -f64::MAX, f64::INFINITY, f64::NEG_INFINITY, f64::NAN,
        ];
        let positive = |x: f64| require_positive("x", x).is_ok();
        let count = |x: f64, minimum: usize| require_count("x", x, minimum).is_ok();
        // A flaw is zero, NaN or positive: never negative, so that flaws add up to zero
        // only where each is zero.
        let valid = |b: Bounds<f64>| {
            let f = b.flaw();
            assert!(f >= 0.0 || f.is_nan(), "{f}");
            f == 0.0
        };
        for &a in &awkward {
            assert_eq!(valid(Bounds::new().positive(a)), positive(a), "{a}");
            assert_eq!(valid(Bounds::of_positive(a)), positive(a), "{a}");
            assert_eq!(valid(Bounds::new().count(a, 2.0)), count(a, 2), "{a}");
            assert_eq!(valid(Bounds::new().finite(a)), a.is_finite(), "{a}");
            for &b in &awkward {
                assert_eq!(valid(Bounds::new().positive(a).positive(b)), positive(a) && positive(b), "{a} {b}");
                assert_eq!(valid(Bounds::of_positive(a).count(b, 1.0)), positive(a) && count(b, 1), "{a} {b}");
                assert_eq!(valid(Bounds::of_positive(a).finite(b)), positive(a) && b.is_finite(), "{a} {b}");
                assert_eq!(valid(Bounds::new().count(a, 2.0).count(b, 1.0)), count(a, 2) && count(b, 1), "{a} {b}");
                for &c in &awkward {
                    let expected = positive(a) && count(b, 1) && positive(c);
                    assert_eq!(valid(Bounds::new().positive(a).count(b, 1.0).positive(c)), expected, "{a} {b} {c}");
                    let expected = count(a, 2) && positive(b) && c.is_finite();
                    assert_eq!(valid(Bounds::new().count(a, 2.0).positive(b).finite(c)), expected, "{a} {b} {c}");
                }
            }
        }
        // k1 > |cz| as k1 − |cz| > 0, with k1 positive and cz finite: as `Design::from_values`.
        for &k1 in &awkward {
            for &cz in &awkward {
                let expected = positive(k1) && cz.is_finite() && k1 > cz.abs();
                assert_eq!(valid(Bounds::new().positive(k1).positive(k1 - cz.abs())), expected, "{k1} {cz}");
            }
        }
    }

    /// Every output written, into `values` (one vector per output) and `valid`.
    pub(crate) fn all_outputs<'a>(values: &'a mut [Vec<f64>], valid: &'a mut [bool]) -> Outputs<'a> {
        let mut out = Outputs::none();
        for (slot, s) in out.values.iter_mut().zip(values.iter_mut()) {
            *slot = Some(&mut s[..]);
        }
        out.valid = Some(valid);
        out
    }

    #[test]
    fn grid_equals_points() {
        use index::*;
        let axes_values: Vec<(usize, Vec<f64>)> = vec![
            (LEAF_THICKNESS, vec![0.003, 0.004, -0.001, 0.0045]),
            (FREQUENCY_HZ, vec![80.0, 95.0, 100.0, 120.0, f64::NAN]),
            (LEAF_COUNT, vec![2.0, 3.0, 4.5]),
            (MASS, vec![10.0, 14.0]),
            (INCLINE_DEG, vec![15.0, 25.0]),
            (PITCH, vec![0.0, f64::INFINITY, 0.1]),
        ];
        let (base, columns, points, points_valid) = grid_vs_points(&axes_values);
        let n = points_valid.len();
        let valid = points_valid.iter().filter(|v| **v).count();
        assert!(valid > 0 && valid < n);
        // And every valid point is the reference.
        for p in (0..n).step_by(7) {
            let mut v = base;
            for (k, c) in &columns {
                v.0[*k] = c[p];
            }
            match reference_point(&v) {
                Ok(r) => {
                    assert!(points_valid[p]);
                    assert!(close(points[10][p], r[10], 1e-10, 0.0));
                }
                Err(_) => assert!(!points_valid[p]),
            }
        }
    }

    /// A long drive axis last (the fast gather), runs not a multiple of the lanes, a
    /// track-angle axis, and jobs that start inside a run.
    #[allow(clippy::type_complexity)]
    fn grid_vs_points(axes_values: &[(usize, Vec<f64>)]) -> (DesignValues, Vec<(usize, Vec<f64>)>, Vec<Vec<f64>>, Vec<bool>) {
        let mut base = DEFAULT_VALUES;
        base.0[index::LEAF_SPACING] = 0.005;
        let (columns, points, points_valid) = grid_vs_points_on(&base, axes_values);
        (base, columns, points, points_valid)
    }

    /// [`grid_vs_points`] on the given base design.
    #[allow(clippy::type_complexity)]
    fn grid_vs_points_on(base: &DesignValues, axes_values: &[(usize, Vec<f64>)]) -> (Vec<(usize, Vec<f64>)>, Vec<Vec<f64>>, Vec<bool>) {
        let base = *base;
        let axes: Vec<(usize, &[f64])> = axes_values.iter().map(|(k, a)| (*k, &a[..])).collect();
        let n: usize = axes.iter().map(|a| a.1.len()).product();
        let mut grid: Vec<Vec<f64>> = vec![vec![0.0; n]; N_OUTPUTS];
        let mut grid_valid = vec![false; n];
        evaluate_grid(&base, &axes, all_outputs(&mut grid, &mut grid_valid)).unwrap();
        let mut columns: Vec<(usize, Vec<f64>)> = axes.iter().map(|&(k, _)| (k, Vec::with_capacity(n))).collect();
        for p in 0..n {
            let mut rest = p;
            for (q, &(_, a)) in axes.iter().enumerate().rev() {
                columns[q].1.push(a[rest % a.len()]);
                rest /= a.len();
            }
        }
        let cols: Vec<(usize, &[f64])> = columns.iter().map(|(k, c)| (*k, &c[..])).collect();
        let mut points: Vec<Vec<f64>> = vec![vec![0.0; n]; N_OUTPUTS];
        let mut points_valid = vec![false; n];
        evaluate_points(&base, &cols, all_outputs(&mut points, &mut points_valid)).unwrap();
        assert_eq!(grid_valid, points_valid);
        for o in 0..N_OUTPUTS {
            for p in 0..n {
                assert_eq!(grid[o][p].to_bits(), points[o][p].to_bits(), "{} at {p}", OUTPUTS[o].name);
            }
        }
        (columns, points, points_valid)
    }

    #[test]
    fn passive_keys_decide_validity_only() {
        use index::*;
        // A base with a [part] table; the part keys and the track height swept past their
        // bounds, in a grid and per point (grid_vs_points: bitwise equal), against the
        // design's own checks; no output depends on them.
        let axes_values: Vec<(usize, Vec<f64>)> = vec![
            (PART_MU_KINETIC, vec![0.2, 0.45, -0.1, f64::NAN]),
            (FREQUENCY_HZ, vec![80.0, 95.0, 100.0]),
            (PART_RESTITUTION, vec![0.0, 0.3, 1.0]),
            (TRACK_HEIGHT, vec![0.0, 0.05, f64::INFINITY]),
        ];
        let mut base = DEFAULT_VALUES;
        for (k, v) in [(PART_MU_STATIC, 0.4), (PART_MU_KINETIC, 0.3), (PART_RESTITUTION, 0.2), (PART_LENGTH, 0.02), (PART_GAP, 0.0)] {
            base.0[k] = v;
        }
        let (columns, points, points_valid) = grid_vs_points_on(&base, &axes_values); // the grid: bitwise the same
        let n = points_valid.len();
        let mut still: Vec<Vec<f64>> = vec![vec![0.0; 3]; N_OUTPUTS];
        let mut still_valid = vec![false; 3];
        let frequencies = [(FREQUENCY_HZ, &axes_values[1].1[..])];
        evaluate_grid(&base, &frequencies, all_outputs(&mut still, &mut still_valid)).unwrap();
        let mut valid = 0;
        for p in 0..n {
            let mut v = base;
            for (k, c) in &columns {
                v.0[*k] = c[p];
            }
            let expected = Design::from_values(&v).is_ok();
            assert_eq!(points_valid[p], expected, "{p}: {:?}", Design::from_values(&v).err());
            let f = (p / 9) % 3; // the frequency's index
            for o in 0..N_OUTPUTS {
                let want = if expected { still[o][f] } else { f64::NAN };
                assert_eq!(points[o][p].to_bits(), want.to_bits(), "{} at {p}", OUTPUTS[o].name);
            }
            valid += usize::from(expected);
        }
        assert_eq!(valid, 3 * 2 * 2); // μk 0.2 (0.45 > μs), every frequency, restitution 0 and 0.3, two heights
    }

    #[test]
    fn grid_fast_path_equals_points() {
        use index::*;
        let freq: Vec<f64> = (0..53).map(|i| 60.0 + 1.3 * i as f64).collect();
        grid_vs_points(&[
            (LEAF_THICKNESS, vec![0.003, 0.004, -0.001]),
            (TRACK_ANGLE_DEG, vec![0.0, 3.0, 95.0]),
            (MASS, vec![10.0, 14.0, 12.0]),
            (AMPLITUDE, vec![100.0, 0.0]),
            (DAMPING, vec![1e-4, 3e-5]),
            (FREQUENCY_HZ, freq.clone()),
        ]);
        // A grid larger than a job, and the angle last (not a drive axis).
        let many: Vec<f64> = (0..211).map(|i| 0.1 + 1e-3 * i as f64).collect();
        grid_vs_points(&[(SPRING_RADIUS, many.clone()), (FREQUENCY_HZ, freq.clone()), (TRACK_ANGLE_DEG, vec![1.0, 2.0])]);
        // Jobs of 8192 points that start inside a run of the last (drive) axis.
        grid_vs_points(&[(SPRING_RADIUS, many.clone()), (FREQUENCY_HZ, freq.clone())]);
        // The drive axis before the spring axis, over several jobs: one table for all.
        grid_vs_points(&[(FREQUENCY_HZ, freq.clone()), (SPRING_RADIUS, many.clone())]);
        // Where the rows come from in each: built by each job where the spring and
        // inertia axes come first (or an axis of length 1 before them), else shared.
        let rows_of = |axes: &[(usize, &[f64])]| {
            let points = axes.iter().map(|a| a.1.len()).product();
            AxialTable::new(&DEFAULT_VALUES, axes, Torsion::SaintVenant, true, points).rows
        };
        let one = [100.0];
        assert!(matches!(rows_of(&[(SPRING_RADIUS, &many), (FREQUENCY_HZ, &freq)]), Rows::PerJob));
        assert!(matches!(rows_of(&[(AMPLITUDE, &one), (SPRING_RADIUS, &many), (FREQUENCY_HZ, &freq)]), Rows::PerJob));
        assert!(matches!(rows_of(&[(FREQUENCY_HZ, &freq), (SPRING_RADIUS, &many)]), Rows::Shared(_)));
        assert!(matches!(rows_of(&[(SPRING_RADIUS, &many), (TRACK_ANGLE_DEG, &[1.0, 2.0]), (MASS, &[10.0, 14.0]), (FREQUENCY_HZ, &freq)]), Rows::Shared(_)));
    }

    #[test]
    fn grid_without_an_axial_table_equals_points() {
        use index::*;
        // Fewer than a block's points per row of the axial table: the jobs compute the
        // axial system per block from the spring packs (inertia axes between the
        // spring axes, a short drive axis, invalid values on both).
        let axes_values: Vec<(usize, Vec<f64>)> = vec![
            (MASS, vec![10.0, 14.0, -1.0]),
            (LEAF_THICKNESS, vec![0.003, 0.004, -0.001, 0.0045]),
            (RADIUS_OF_GYRATION, vec![0.15, 0.2]),
            (LEAF_LENGTH, vec![0.1, 0.15, 0.2]),
            (FREQUENCY_HZ, vec![50.0, 60.0]),
        ];
        let points: usize = axes_values.iter().map(|a| a.1.len()).product();
        let axes: Vec<(usize, &[f64])> = axes_values.iter().map(|(k, v)| (*k, v.as_slice())).collect();
        assert!(matches!(AxialTable::new(&DEFAULT_VALUES, &axes, Torsion::SaintVenant, true, points).rows, Rows::None));
        let (_, _, _, valid) = grid_vs_points(&axes_values);
        assert!(valid.iter().any(|v| *v) && !valid.iter().all(|v| *v));
        // One row per point, over several jobs; and a short drive axis last.
        let t: Vec<f64> = (0..300).map(|i| 0.002 + 1e-5 * i as f64).collect();
        let m: Vec<f64> = (0..40).map(|i| 5.0 + 0.5 * i as f64).collect();
        grid_vs_points(&[(LEAF_THICKNESS, t.clone()), (MASS, m.clone())]);
        let f: Vec<f64> = (0..5).map(|i| 50.0 + 10.0 * i as f64).collect();
        grid_vs_points(&[(LEAF_THICKNESS, t), (MASS, m), (FREQUENCY_HZ, f)]);
        // No spring pack shared by two points (spring axes alone): no tables at all,
        // the spring packs per block too; over several jobs, with invalid values.
        let w: Vec<f64> = (0..40).map(|i| 0.02 + 1e-3 * i as f64).collect();
        let n_springs: Vec<f64> = vec![3.0, 2.5, 4.0];
        let thickness: Vec<f64> = (0..90).map(|i| 0.0025 + 3e-5 * i as f64).collect();
        let axes: Vec<(usize, &[f64])> = vec![(LEAF_WIDTH, &w), (SPRING_COUNT, &n_springs), (LEAF_THICKNESS, &thickness)];
        let table = AxialTable::new(&DEFAULT_VALUES, &axes, Torsion::SaintVenant, true, w.len() * 3 * thickness.len());
        assert!(table.springs.is_none() && matches!(table.rows, Rows::None));
        let (_, _, _, valid) = grid_vs_points(&[(LEAF_WIDTH, w), (SPRING_COUNT, n_springs), (LEAF_THICKNESS, thickness)]);
        assert!(valid.iter().any(|v| *v) && !valid.iter().all(|v| *v));
        // The table is built where rows are shared by a block or more.
        let long: Vec<f64> = (0..8).map(|i| 50.0 + i as f64).collect();
        let axes: Vec<(usize, &[f64])> = vec![(LEAF_THICKNESS, &axes_values[1].1), (FREQUENCY_HZ, &long)];
        assert!(AxialTable::new(&DEFAULT_VALUES, &axes, Torsion::SaintVenant, true, 32).has_rows());
    }

    #[test]
    fn grid_of_spring_axes_only_and_long_jobs() {
        use index::*;
        let t: Vec<f64> = (0..300).map(|i| 0.002 + 1e-5 * i as f64).collect();
        let l: Vec<f64> = (0..70).map(|i| 0.1 + 1e-3 * i as f64).collect();
        let axes: Vec<(usize, &[f64])> = vec![(LEAF_LENGTH, &l), (LEAF_THICKNESS, &t)];
        let n = t.len() * l.len();
        let mut base = DEFAULT_VALUES;
        base.0[LEAF_SPACING] = 0.01;
        let mut major = vec![0.0; n];
        let mut out = Outputs::none();
        out.values[10] = Some(&mut major[..]);
        evaluate_grid(&base, &axes, out).unwrap();
        for p in (0..n).step_by(997) {
            let mut v = base;
            v.0[LEAF_LENGTH] = l[p / t.len()];
            v.0[LEAF_THICKNESS] = t[p % t.len()];
            let r = reference_point(&v).unwrap();
            assert!(close(major[p], r[10], 1e-10, 0.0));
        }
    }

    #[test]
    fn every_job_runs_once_whatever_the_pool() {
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            for jobs in [0, 1, 2, 5, 100] {
                use std::sync::atomic::{AtomicUsize, Ordering};
                let counts: Vec<AtomicUsize> = (0..jobs).map(|_| AtomicUsize::new(0)).collect();
                // From outside the pool (as Python calls) and from one of its threads.
                let run = || run_jobs((0..jobs).map(|j| 10 * j).collect(), |j, job| {
                    assert_eq!(job, 10 * j);
                    counts[j].fetch_add(1, Ordering::Relaxed);
                });
                run();
                pool.install(run);
                assert!(counts.iter().all(|c| c.load(Ordering::Relaxed) == 2), "{threads} threads, {jobs} jobs");
            }
        }
    }

    #[test]
    fn bad_calls_are_errors() {
        let a = [1.0, 2.0];
        let b = [1.0, 2.0, 3.0];
        let mut x = [0.0; 2];
        let mut out = Outputs::none();
        out.values[0] = Some(&mut x[..]);
        let e = evaluate_points(&DEFAULT_VALUES, &[(index::MASS, &b)], out).unwrap_err().to_string();
        assert!(e.contains("bowl.mass: has 3 points"), "{e}");
        let mut out = Outputs::none();
        out.values[0] = Some(&mut x[..]);
        let e = evaluate_points(&DEFAULT_VALUES, &[(index::TORSION, &a)], out).unwrap_err().to_string();
        assert!(e.contains("springs.leaf.torsion") && e.contains("bowl.mass"), "{e}");
        let mut out = Outputs::none();
        out.values[0] = Some(&mut x[..]);
        let e = evaluate_grid(&DEFAULT_VALUES, &[(index::MASS, &a), (index::MASS, &a)], out).unwrap_err().to_string();
        assert!(e.contains("twice"), "{e}");
        let mut out = Outputs::none();
        out.values[0] = Some(&mut x[..]);
        let e = evaluate_grid(&DEFAULT_VALUES, &[(index::MASS, &[])], out).unwrap_err().to_string();
        assert!(e.contains("empty"), "{e}");
        let mut out = Outputs::none();
        out.values[0] = Some(&mut x[..]);
        assert!(evaluate_grid(&DEFAULT_VALUES, &[(index::MASS, &b)], out).is_err());
        assert!(output_index("nope").unwrap_err().to_string().contains("xi, gamma"));
        // No axes: one point, the base design.
        let (mut g, mut p) = ([0.0], [0.0]);
        let mut out = Outputs::none();
        out.values[10] = Some(&mut g[..]);
        evaluate_grid(&DEFAULT_VALUES, &[], out).unwrap();
        let mut out = Outputs::none();
        out.values[10] = Some(&mut p[..]);
        evaluate_points(&DEFAULT_VALUES, &[], out).unwrap();
        assert!(g[0] > 0.0 && g[0] == p[0]);
    }

    #[test]
    fn all_instruction_sets_agree_bitwise() {
        let mut rng = Rng(5);
        let designs: Vec<DesignValues> = (0..64).map(|_| random_design(&mut rng)).collect();
        let keys: Vec<usize> = (0..N_KEYS).filter(|&k| is_sweepable(k)).collect();
        let columns: Vec<(usize, Vec<f64>)> = keys.iter().map(|&k| (k, designs.iter().map(|d| d.0[k]).collect())).collect();
        let cols: Vec<(usize, &[f64])> = columns.iter().map(|(k, c)| (*k, &c[..])).collect();
        let run = |f: Features| {
            let mut outs: Vec<Vec<f64>> = vec![vec![0.0; 64]; N_OUTPUTS];
            let mut valid = vec![false; 64];
            let mut out = all_outputs(&mut outs, &mut valid);
            let torsion = Torsion::of(&DEFAULT_VALUES);
            f.run(PointsJob { base: &DEFAULT_VALUES, columns: &cols, torsion, fixed_ok: true, start: 0, len: 64, out: &mut out });
            outs
        };
        let baseline = run(Features::Baseline);
        // Every instruction set this processor has, not only the widest.
        let mut others = vec![];
        #[cfg(target_arch = "x86_64")]
        {
            if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
                others.push(Features::Avx2);
            }
            if is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("avx512dq") && is_x86_feature_detected!("avx512vl") {
                others.push(Features::Avx512);
            }
        }
        for f in others {
            let got = run(f);
            for o in 0..N_OUTPUTS {
                for p in 0..64 {
                    assert_eq!(baseline[o][p].to_bits(), got[o][p].to_bits(), "{} with {f:?}", OUTPUTS[o].name);
                }
            }
        }
    }
}
