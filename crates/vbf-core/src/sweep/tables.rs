//! The tables a grid computes once for many points: the validity of its passive axes,
//! the spring packs per combination of its spring axes, and the axial systems per
//! combination of its spring and inertia axes.

// The kernels index several lane arrays with one lane index: the form the vectoriser wants.
#![allow(clippy::needless_range_loop)]

use super::blocks::{axial_from_springs, spring_block, SpringBlock, Torsion};
use super::dispatch::{run_jobs, Features, Job, JOB};
use super::grid::{multi_index, odometer_step, MAX_AXES};
use super::keys::{is_axial_key, is_passive, is_spring_key, passive_valid};
use super::lanes::{Lane, LaneGroup, LANES};
use crate::design::{DesignValues, N_KEYS};

/// The validity of every combination of a grid's passive axes ([`is_passive`]), C order.
pub(super) struct PassiveTable {
    /// Per axis of the grid, its length and its stride among the passive axes (0 for others).
    axes: Vec<(usize, usize)>,
    valid: Vec<bool>,
}

impl PassiveTable {
    /// None when no axis is passive.
    pub(super) fn new(base: &DesignValues, axes: &[(usize, &[f64])]) -> Option<PassiveTable> {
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
    pub(super) fn valid(&self, mut i: usize) -> bool {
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
pub(super) struct AxialTable {
    /// Positions in `axes` of the spring and inertia axes, of the inertia axes, and of
    /// the spring axes.
    pub(super) positions: Vec<usize>,
    pub(super) inertia_positions: Vec<usize>,
    pub(super) spring_positions: Vec<usize>,
    /// Per grid axis, its stride among the spring axes (0 for the others).
    pub(super) pack_strides: Vec<usize>,
    /// None when no spring pack is shared by two points (a grid of spring axes alone):
    /// the jobs compute them per block, along the last axis in runs of whole blocks, and
    /// there is no axial table either (a table would compute each pack once, as the
    /// jobs do, and add its memory).
    pub(super) springs: Option<Vec<SpringRow>>,
    pub(super) torsion: Torsion,
    pub(super) fixed_ok: bool,
    /// The axial system per row: see [`Rows`].
    pub(super) rows: Rows,
    /// Per axis of `positions`, its stride among the spring packs (0 for an inertia
    /// axis), and the positions in `positions` of the inertia axes: how a row finds its
    /// spring pack and inertia keys.
    row_pack_strides: Vec<usize>,
    row_inertia_axes: Vec<usize>,
}

/// Where a grid's points find their axial system (ξ, γ, u, the inertia, the natural
/// frequencies), one row per combination of the spring and inertia axes.
pub(super) enum Rows {
    /// No rows: the grid has fewer than [`LANES`] points per row. A grid of spring and
    /// inertia axes alone (a design swept at the mains frequency, say) would have a
    /// table as large as itself, new memory that its jobs would only read back row by
    /// row; they compute the axial system per block from the spring packs instead.
    None,
    /// One table for the whole grid, built before the jobs: where some other axis comes
    /// before a spring or inertia axis, a job's points come back to rows it has left.
    Shared(Vec<AxialRow>),
    /// Built by each job for itself: where the spring and inertia axes come first (the
    /// drive axes after them, as in most grids), a job's points visit consecutive rows,
    /// each once, and the job builds those: the table is built in parallel, with no
    /// thread waiting while the calling thread builds it, and the rows are in the
    /// cache when read.
    PerJob,
}

impl AxialTable {
    pub(super) fn has_rows(&self) -> bool {
        !matches!(self.rows, Rows::None)
    }

    /// Rows `first..=last` of the grid with these axes (a job's, for [`Rows::PerJob`]).
    #[inline(always)]
    pub(super) fn build_rows<T: LaneGroup>(&self, base: &DesignValues, axes: &[(usize, &[f64])], first: usize, last: usize) -> Vec<AxialRow> {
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
pub(super) struct AxialRow {
    pub(super) xi: f64,
    pub(super) gamma: f64,
    pub(super) u: f64,
    pub(super) f_low: f64,
    pub(super) f_high: f64,
    pub(super) n11: f64,
    pub(super) m: f64,
    pub(super) flaw: f64,
}

/// The spring pack of one combination of the spring axes: ξ, γ, u and the flaw of the
/// spring keys (see [`flaw`](super::checks::flaw)).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct SpringRow {
    pub(super) xi: f64,
    pub(super) gamma: f64,
    pub(super) u: f64,
    pub(super) flaw: f64,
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
    pub(super) fn new(base: &DesignValues, axes: &[(usize, &[f64])], torsion: Torsion, fixed_ok: bool, points: usize) -> AxialTable {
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
