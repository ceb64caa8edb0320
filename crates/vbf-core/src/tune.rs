//! Tuning one numeric key of a design: to a margin of the working mode above the drive
//! (`f_mode / f_drive − 1 = target`), or to the largest track ellipse at the drive (πab
//! maximal: the paper's resonance condition, §VI, with the drive frequency fixed).
//!
//! The search: a scan of the key's range ([`scan`]), whose ends where the design refuses
//! a value are found by bisection and returned as results ([`Edge`], [`Limit`]: the last
//! valid value and why validity ends there), then on each bracket the scan shows
//! - for a margin, Brent's root ([`crate::numeric::try_brent_root`]) of
//!   `f_mode,i / f_drive − 1 − target` for each axial mode i that changes sign between
//!   neighbouring samples, kept where mode i is the working mode;
//! - for the area, Brent's maximiser ([`crate::numeric::try_brent_max`]) around each
//!   interior sample larger than its neighbours, refined where it can be as the root of
//!   the Richardson-extrapolated central-difference slope.
//!
//! Count keys (`springs.leaf.count`, …) take whole numbers: the two either side of the
//! target margin, or the largest area with its neighbours. What cannot be reached is an
//! [`Outcome`] too, with what the range does reach, for the caller to say.

use crate::design::Value;
use crate::error::{format_g, Result, VbfError};
use crate::layout::FullDesign;
use crate::numeric::{try_brent_max, try_brent_root};
use crate::vary::{scale, value_of, KeyKind, State, Varied};

/// The default scan: this many points per decade, from 1/10 to 10 times the current value.
pub const PER_DECADE: i32 = 24;
/// The default scan's decades either side of the current value.
pub const DECADES: i32 = 1;

/// Why the valid values of a searched range end where they do.
#[derive(Debug, Clone, PartialEq)]
pub enum Limit {
    /// The design refuses the value just past the edge: its check's message, quoting a
    /// value a person would type (the shortest decimal past the edge that is refused).
    Refused(String),
    /// The end of the range searched: the caller's bounds, or the default scan's.
    RangeEnd,
    /// The least value a count key allows, where its own scan starts.
    LeastCount,
}

/// An end of the searched range: the last valid value and why validity ends there.
#[derive(Debug, Clone, PartialEq)]
pub struct Edge {
    pub value: f64,
    pub limit: Limit,
    /// The valid values reach down to a refused 0 (a thickness must be > 0): there is no
    /// last one, and `value` is the last one tried.
    pub open: bool,
}

impl Edge {
    fn at(value: f64, limit: Limit) -> Edge {
        Edge { value, limit, open: false }
    }
}

/// The valid samples of a scan, in connected stretches (ascending), and the edges of the
/// whole: the lowest stretch's low end, the highest's high end.
#[derive(Debug, Clone)]
pub struct Scan {
    pub runs: Vec<Vec<State>>,
    pub low: Edge,
    pub high: Edge,
}

impl Scan {
    pub fn states(&self) -> impl Iterator<Item = &State> {
        self.runs.iter().flatten()
    }
}

/// What to tune for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Objective {
    /// The working mode at this margin above the drive (negative: below).
    Margin(f64),
    /// The largest track area πab at the drive frequency.
    MaxArea,
}

/// A solution.
#[derive(Debug, Clone)]
pub struct Tuned {
    pub best: State,
    /// The design with the key (and with `keep_gap` the spacing) at the solution.
    pub design: FullDesign,
    /// The keys changed, with their values.
    pub changes: Vec<(String, f64)>,
    /// The interval of the scan in which the solution was refined.
    pub bracket: (f64, f64),
    pub iterations: usize,
    /// False for a count key's whole number (the nearer of `neighbours`).
    pub exact: bool,
    /// A count key's whole numbers either side of the target margin, or of the largest
    /// area.
    pub neighbours: Option<(State, State)>,
    /// Further values meeting the target in the range.
    pub others: Vec<f64>,
    /// The end of a stretch of the scan where the area is larger than at the solution.
    pub larger_at_edge: Option<State>,
}

/// How the search ended.
#[derive(Debug, Clone)]
pub enum Outcome {
    Tuned(Box<Tuned>),
    /// No value in the range gives the target margin.
    Unreachable { low: Edge, high: Edge, reach: Reach },
    /// The area has no interior maximum in the range: `edge` is the end of a stretch of
    /// the scan with the largest area.
    NoInteriorMaximum { low: Edge, high: Edge, edge: State },
    /// The design refuses every value of the range: the first value's reason, how many
    /// values were refused, and the last one.
    NoValidValue { first_reason: String, refused: usize, last: f64 },
}

/// The margins a scan reaches.
#[derive(Debug, Clone, PartialEq)]
pub struct Reach {
    pub lowest: f64,
    pub highest: f64,
    /// How many valid samples, and the first one's value.
    pub samples: usize,
    pub first: f64,
}

/// The result of [`tune`]: the given design's state, the outcome, and how many designs
/// the search evaluated.
#[derive(Debug, Clone)]
pub struct Search {
    pub start: State,
    pub outcome: Outcome,
    pub evaluations: usize,
}

/// The values a scan samples: whole numbers of a count key (from its least value to
/// max(10 × now, least + 9) by default); else 24 a decade geometrically over `bounds`
/// of one sign (65 at least), 65 evenly over bounds reaching 0 or across it (with the
/// start when it lies in them), or by default ±(1/10 to 10 times the current value's
/// scale), 0, and the start, with the gap between ±(1/10 of the scale) and 0 filled in
/// eighths when the design allows 0 (a signed key).
fn grid(varied: &Varied, start: f64, bounds: Option<(f64, f64)>, zero_valid: bool) -> Vec<f64> {
    if let Some((lo, hi)) = bounds {
        if varied.is_count() {
            return whole_numbers(lo.ceil(), hi.floor());
        }
        if lo > 0.0 {
            let ratio = hi / lo;
            let n = 65.max((ratio.log10() * f64::from(PER_DECADE)) as i64 + 2);
            return (0..n).map(|i| lo * ratio.powf(i as f64 / (n - 1) as f64)).collect();
        }
        let mut values: Vec<f64> = (0..65).map(|i| lo + (hi - lo) * f64::from(i) / 64.0).collect();
        // The start too, when it lies in the range: a range reaching far past 0 into
        // refused values can leave every step outside the valid part (a thickness in
        // (-1, 0.1) m: steps of 1.7 mm, the valid part (0, 4.5 mm] missed), and the
        // bisection to the checks needs one valid sample to start from.
        if lo <= start && start <= hi && !values.contains(&start) {
            values.push(start);
            values.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
        }
        return values;
    }
    if let KeyKind::Count(minimum) = varied.kind {
        let top = (10.0 * start.trunc()).max(minimum as f64 + 9.0);
        return whole_numbers(minimum as f64, top);
    }
    let s = scale(varied.unit, start);
    let positive: Vec<f64> = (-DECADES * PER_DECADE..=DECADES * PER_DECADE).map(|k| s * 10f64.powf(f64::from(k) / f64::from(PER_DECADE))).collect();
    let mut values: Vec<f64> = vec![0.0];
    values.extend(positive.iter().copied());
    values.extend(positive.iter().map(|x| -x));
    if start.is_finite() {
        values.push(start);
    }
    if zero_valid {
        // A signed key: fill the gap between ±(1/10 of the scale) and 0.
        values.extend((-8..=8).map(|k| positive[0] * f64::from(k) / 8.0));
    }
    // Ascending and distinct (+0 and −0 one value, the first given kept).
    values.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    values.dedup_by(|b, a| a == b);
    values
}

fn whole_numbers(lo: f64, hi: f64) -> Vec<f64> {
    let mut values = Vec::new();
    let mut n = lo;
    while n <= hi {
        values.push(n);
        n += 1.0;
    }
    values
}

/// `x` rounded to `digits` significant digits away from `good` (0, a non-finite `x` and
/// a subnormal one's round-off as they are).
pub fn past(x: f64, good: f64, digits: usize) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let step = 10f64.powf(x.abs().log10().floor() - digits as f64 + 1.0);
    if step == 0.0 || !step.is_finite() {
        return x;
    }
    let n = if x > good { (x / step).ceil() } else { (x / step).floor() };
    format_g(n * step, digits).parse().unwrap_or(x)
}

/// Bisect between a valid value `good` and a refused one `bad` (refused for `reason`)
/// for the last valid one, to 1e-12: geometrically between values of one sign (relative
/// to the value), linearly from a valid 0 (relative to their distance). Across 0, 0 is
/// tried first: where the check is of the sign, the edge is there. Valid values reaching
/// down to 0 itself refused (a thickness must be > 0) have no last one: the edge is
/// `open`. The state at the edge is returned when it was evaluated there.
fn edge(varied: &mut Varied, good: f64, bad: f64, reason: String) -> (Option<State>, Edge) {
    let (mut good, mut bad, mut reason) = (good, bad, reason);
    let mut state = None;
    if bad == 0.0 || (good != 0.0 && (good > 0.0) != (bad > 0.0)) {
        if bad != 0.0 {
            match varied.state(0.0) {
                Ok(s) => {
                    state = Some(s);
                    good = 0.0;
                }
                Err(e) => {
                    bad = 0.0;
                    reason = e.to_string();
                }
            }
        }
        if bad == 0.0 {
            let tiny = 1e-12 * good;
            match varied.state(tiny) {
                Ok(_) => return (None, Edge { value: good, limit: Limit::Refused(reason), open: true }),
                Err(e) => {
                    bad = tiny;
                    reason = e.to_string();
                }
            }
        }
    }
    let linear = good == 0.0;
    let distance = (good - bad).abs();
    while (good - bad).abs() > 1e-12 * if linear { distance } else { good.abs() } {
        let mid = if linear { 0.5 * (good + bad) } else { (good * bad).sqrt().copysign(good) };
        if mid == good || mid == bad {
            break;
        }
        match varied.state(mid) {
            Ok(s) => {
                state = Some(s);
                good = mid;
            }
            Err(e) => {
                bad = mid;
                reason = e.to_string();
            }
        }
    }
    let state = state.filter(|s| s.value == good);
    // Say why in a value a person would type: the shortest decimal just past the edge
    // (within 0.1 % of the last refused value) that is refused too, rather than the
    // bisection's last midpoint ("thickness = 0.004501", not "= 0.004500000000000297").
    for digits in 1..16 {
        let p = past(bad, good, digits);
        if (p - bad).abs() > 1e-3 * bad.abs() {
            continue;
        }
        if let Err(e) = varied.state(p) {
            reason = e.to_string();
            break;
        }
    }
    (state, Edge::at(good, Limit::Refused(reason)))
}

/// The state at each value of the grid, or why the design refuses it.
fn sample(varied: &mut Varied, grid: &[f64]) -> Vec<(f64, std::result::Result<State, String>)> {
    grid.iter().map(|&x| (x, varied.state(x).map_err(|e| e.to_string()))).collect()
}

fn refused(samples: &[(f64, std::result::Result<State, String>)], i: usize) -> String {
    match &samples[i].1 {
        Err(reason) => reason.clone(),
        Ok(_) => String::new(),
    }
}

/// The scan of the key's range (`bounds`, or the default), its valid stretches and their
/// edges; `Err` with the outcome when the design refuses every value.
pub fn scan(varied: &mut Varied, start: f64, bounds: Option<(f64, f64)>) -> Searched<Scan> {
    let count = varied.is_count();
    let zero_valid = bounds.is_none() && !count && varied.state(0.0).is_ok();
    let mut grid_values = grid(varied, start, bounds, zero_valid);
    let mut samples = sample(varied, &grid_values);
    // The ends of a user's range that the design refuses, found by bisection: (low, high).
    let mut given: [Option<Edge>; 2] = [None, None];
    let valid: Vec<usize> = (0..samples.len()).filter(|&i| samples[i].1.is_ok()).collect();
    if let (Some((lo0, hi0)), false, Some(&first), Some(&last)) = (bounds, count, valid.first(), valid.last()) {
        if first > 0 || last < samples.len() - 1 {
            // A range reaching far into values the design refuses leaves the valid part
            // few samples (--range=-1:0.0044 for a thickness left it one, and no bracket
            // of the margin's root), and the result depends on how far the range reaches.
            // The valid part's ends by bisection, then a scan of it alone: the same
            // samples whatever lies beyond them (a thickness from -1 m as from 0).
            let (mut lo, mut hi) = (lo0, hi0);
            if first > 0 {
                let (_, e) = edge(varied, grid_values[first], grid_values[first - 1], refused(&samples, first - 1));
                // Valid down to a refused 0: scan from 0, as a range from 0 does.
                (lo, given[0]) = if e.open { (0.0, None) } else { (e.value, Some(e)) };
            }
            if last < samples.len() - 1 {
                let (_, e) = edge(varied, grid_values[last], grid_values[last + 1], refused(&samples, last + 1));
                (hi, given[1]) = if e.open { (0.0, None) } else { (e.value, Some(e)) };
            }
            if lo < hi && (lo, hi) != (lo0, hi0) {
                grid_values = grid(varied, start, Some((lo, hi)), false);
                samples = sample(varied, &grid_values);
            } else {
                given = [None, None];
            }
        }
    }
    // A count's own scan starts at the key's least value: nothing lies below it to search.
    let least = if count && bounds.is_none() { Limit::LeastCount } else { Limit::RangeEnd };
    let mut runs: Vec<Vec<State>> = Vec::new();
    let mut edges: Vec<(Edge, Edge)> = Vec::new();
    let n = samples.len();
    let mut i = 0;
    while i < n {
        if samples[i].1.is_err() {
            i += 1;
            continue;
        }
        let mut j = i;
        while j + 1 < n && samples[j + 1].1.is_ok() {
            j += 1;
        }
        let mut run: Vec<State> = samples[i..=j].iter().filter_map(|(_, s)| s.as_ref().ok().cloned()).collect();
        let mut ends: Vec<Edge> = Vec::with_capacity(2);
        for (end, outside, low) in [(i, i.checked_sub(1), true), (j, Some(j + 1).filter(|&o| o < n), false)] {
            let x = samples[end].0;
            let Some(outside) = outside else {
                let side = if low { 0 } else { 1 };
                ends.push(given[side].clone().unwrap_or_else(|| Edge::at(x, if low { least.clone() } else { Limit::RangeEnd })));
                continue;
            };
            let (bad, reason) = (samples[outside].0, refused(&samples, outside));
            if bounds.is_none() && (x == 0.0 || bad == 0.0 || (x > 0.0) != (bad > 0.0)) {
                // Across 0: the default grid has a gap between ±(1/10 of the scale) and
                // 0, so the search ends here; a user's grid is bisected to the checks.
                ends.push(Edge::at(x, Limit::RangeEnd));
                continue;
            }
            if count {
                ends.push(Edge::at(x, Limit::Refused(reason)));
                continue;
            }
            let (state, e) = edge(varied, x, bad, reason);
            if let Some(s) = state {
                if low {
                    run.insert(0, s);
                } else {
                    run.push(s);
                }
            }
            ends.push(e);
        }
        let high = ends.pop().expect("two ends");
        let low = ends.pop().expect("two ends");
        runs.push(run);
        edges.push((low, high));
        i = j + 1;
    }
    if runs.is_empty() {
        // Every value refused, each for its own value: the first reason, and how many.
        return Err(Box::new(Outcome::NoValidValue { first_reason: refused(&samples, 0), refused: n, last: samples[n - 1].0 }));
    }
    let low = edges[0].0.clone();
    let high = edges[edges.len() - 1].1.clone();
    Ok(Scan { runs, low, high })
}

/// How far `x` is from the start, to choose the nearest of several solutions: |ln(x /
/// start)| between values > 0 (a factor), else |x − start| in units of the key's scale.
fn distance(varied: &Varied, start: f64, x: f64) -> f64 {
    if !start.is_finite() {
        return x.abs() / scale(varied.unit, start);
    }
    if start > 0.0 && x > 0.0 {
        return (x / start).ln().abs();
    }
    (x - start).abs() / scale(varied.unit, start)
}

/// The states evaluated during one refinement, so the solution found among them is not
/// evaluated again.
struct Seen(Vec<State>);

impl Seen {
    fn get(&self, x: f64) -> Option<&State> {
        self.0.iter().find(|s| s.value == x)
    }

    fn state(&mut self, varied: &mut Varied, x: f64) -> Result<State> {
        if let Some(s) = self.get(x) {
            return Ok(s.clone());
        }
        let s = varied.state(x)?;
        self.0.push(s.clone());
        Ok(s)
    }

    /// Evaluated whenever asked (a root finder's steps, new points but for round-off),
    /// and kept for the end.
    fn fresh(&mut self, varied: &mut Varied, x: f64) -> Result<State> {
        let s = varied.state(x)?;
        self.0.push(s.clone());
        Ok(s)
    }
}

/// Brent's root to round-off: the tolerance of 4ε in x (relative to the bracket's ends
/// and to the iterate).
fn root_tolerance(a: f64, b: f64) -> f64 {
    4.0 * f64::EPSILON * a.abs().max(b.abs())
}

fn unreachable(scan: Scan) -> Box<Outcome> {
    let margins: Vec<f64> = scan.states().map(|s| s.margin).collect();
    let lowest = margins.iter().copied().fold(f64::INFINITY, f64::min);
    let highest = margins.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let first = scan.states().next().map_or(f64::NAN, |s| s.value);
    Box::new(Outcome::Unreachable { reach: Reach { lowest, highest, samples: margins.len(), first }, low: scan.low, high: scan.high })
}

/// A step of the search, or how it ended without a solution.
pub type Searched<T> = std::result::Result<T, Box<Outcome>>;

/// A solution before its design is made.
struct Found {
    best: State,
    bracket: (f64, f64),
    iterations: usize,
    exact: bool,
    neighbours: Option<(State, State)>,
    others: Vec<f64>,
    larger_at_edge: Option<State>,
}

fn margin_real(varied: &mut Varied, scan: Scan, start: f64, target: f64) -> Searched<Found> {
    let mut roots: Vec<(State, (f64, f64), usize)> = Vec::new();
    for run in &scan.runs {
        for s in run {
            if s.margin == target {
                roots.push((s.clone(), (s.value, s.value), 0));
            }
        }
        for pair in run.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            if a.axial_hz.len() != b.axial_hz.len() {
                continue;
            }
            for i in 0..a.axial_hz.len() {
                let (ga, gb) = (a.mode_margin(i) - target, b.mode_margin(i) - target);
                if ga == 0.0 || gb == 0.0 || (ga < 0.0) == (gb < 0.0) {
                    continue;
                }
                let mut seen = Seen(Vec::new());
                let g = |x: f64| -> Result<f64> {
                    let s = seen.fresh(varied, x)?;
                    // The axial modes are as many throughout a stretch of one key (a count
                    // could change them, and is not solved by roots).
                    s.axial_hz.get(i).map(|_| s.mode_margin(i) - target).ok_or_else(|| VbfError::model("the number of axial modes changed"))
                };
                let Ok((x, iterations)) = try_brent_root(g, a.value, b.value, ga, gb, root_tolerance(a.value, b.value)) else { continue };
                let Ok(s) = seen.state(varied, x) else { continue };
                if s.mode_index() == i {
                    // That mode is the working one there.
                    roots.push((s, (a.value, b.value), iterations));
                }
            }
        }
    }
    if roots.is_empty() {
        return Err(unreachable(scan));
    }
    roots.sort_by(|p, q| distance(varied, start, p.0.value).partial_cmp(&distance(varied, start, q.0.value)).unwrap_or(std::cmp::Ordering::Equal));
    let mut roots = roots.into_iter();
    let (best, bracket, iterations) = roots.next().expect("a root");
    let others = distinct_sorted(roots.map(|r| r.0.value).filter(|&v| v != best.value).collect());
    Ok(Found { best, bracket, iterations, exact: true, neighbours: None, others, larger_at_edge: None })
}

fn distinct_sorted(mut values: Vec<f64>) -> Vec<f64> {
    values.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    values.dedup_by(|b, a| a == b);
    values
}

fn margin_count(varied: &Varied, scan: Scan, start: f64, target: f64) -> Searched<Found> {
    // A whole number whose margin is the target to 1e-9 (as one tuned before by a
    // continuous key is, to the root finder's tolerance) gives it: not two either side.
    let hits = |s: &State| (s.margin - target).abs() <= 1e-9;
    let mut pairs: Vec<(&State, &State, bool)> = Vec::new();
    for run in &scan.runs {
        for s in run {
            if hits(s) {
                pairs.push((s, s, true));
            }
        }
        for pair in run.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            let (ga, gb) = (a.margin - target, b.margin - target);
            // The same mode either side: where the working mode jumps to another (on a
            // base, from the springs' mode to one of the feet's), its margin jumps too,
            // across the target without reaching it.
            if !(hits(a) || hits(b)) && (ga < 0.0) != (gb < 0.0) && a.mode_index() == b.mode_index() {
                pairs.push((a, b, false));
            }
        }
    }
    if pairs.is_empty() {
        return Err(unreachable(scan));
    }
    let near = |p: &(&State, &State, bool)| distance(varied, start, p.0.value).min(distance(varied, start, p.1.value));
    pairs.sort_by(|p, q| near(p).partial_cmp(&near(q)).unwrap_or(std::cmp::Ordering::Equal));
    let (a, b, exact) = pairs[0];
    let best = if (a.margin - target).abs() <= (b.margin - target).abs() { a } else { b };
    let others = distinct_sorted(pairs[1..].iter().map(|p| p.0.value).collect());
    Ok(Found { best: best.clone(), bracket: (a.value, b.value), iterations: 0, exact, neighbours: Some((a.clone(), b.clone())), others, larger_at_edge: None })
}

/// The state of largest area among the ends of the scan's stretches (the first of equals).
fn largest_at_an_edge(scan: &Scan) -> State {
    let mut best: Option<&State> = None;
    for run in &scan.runs {
        for end in [&run[0], &run[run.len() - 1]] {
            if best.is_none_or(|b| end.area > b.area) {
                best = Some(end);
            }
        }
    }
    best.expect("a scan has a stretch").clone()
}

/// The Richardson-extrapolated central-difference slope of the area at `t`,
/// (4 D(h/2) − D(h)) / 3: the error of each difference, O(h²), cancelled to O(h⁴).
fn area_slope(varied: &mut Varied, seen: &mut Seen, t: f64, h: f64) -> Result<f64> {
    let d1 = (seen.state(varied, t + h)?.area - seen.state(varied, t - h)?.area) / (2.0 * h);
    let d2 = (seen.state(varied, t + h / 2.0)?.area - seen.state(varied, t - h / 2.0)?.area) / h;
    Ok((4.0 * d2 - d1) / 3.0)
}

/// Refine a maximum of the area found to ~1e-8 (Brent's maximiser stops at √ε of the
/// value: the area is flat there to round-off) as the root of [`area_slope`] with h =
/// 10⁻⁴ of the value, when that root is bracketed within 10⁻⁶ of the value either side
/// and the area there is no smaller. Gives the value and the root finder's iterations
/// (0 when it keeps `x`).
fn polish_max(varied: &mut Varied, seen: &mut Seen, x: f64, lo: f64, hi: f64) -> (f64, usize) {
    let scale = if x != 0.0 { x.abs() } else { lo.abs().max(hi.abs()) };
    let h = 1e-4 * scale;
    let width = 1e-6 * scale;
    let (a, b) = (x - width, x + width);
    if a - h < lo || b + h > hi {
        return (x, 0);
    }
    match slope_root(varied, seen, x, (a, b), h) {
        Ok(Some(found)) => found,
        _ => (x, 0),
    }
}

fn slope_root(varied: &mut Varied, seen: &mut Seen, x: f64, (a, b): (f64, f64), h: f64) -> Result<Option<(f64, usize)>> {
    let (sa, sb) = (area_slope(varied, seen, a, h)?, area_slope(varied, seen, b, h)?);
    if !(sa > 0.0 && 0.0 > sb) {
        return Ok(None);
    }
    let (root, iterations) = try_brent_root(|t| area_slope(varied, seen, t, h), a, b, sa, sb, root_tolerance(a, b))?;
    let better = seen.state(varied, root)?.area >= seen.state(varied, x)?.area;
    Ok(better.then_some((root, iterations)))
}

/// The maximum of the area in `[left, right]` around `mid`, a sample larger than both.
fn area_max(varied: &mut Varied, left: &State, mid: &State, right: &State) -> Result<(State, usize)> {
    let mut seen = Seen(vec![mid.clone()]);
    let (x, _, iterations) = try_brent_max(|t| seen.state(varied, t).map(|s| s.area), left.value, right.value, mid.value, mid.area, 1.5e-8)?;
    let (x, polish) = polish_max(varied, &mut seen, x, left.value, right.value);
    Ok((seen.state(varied, x)?, iterations + polish))
}

fn area_real(varied: &mut Varied, scan: Scan) -> Searched<Found> {
    let mut candidates: Vec<(State, (f64, f64), usize)> = Vec::new();
    let edge_best = largest_at_an_edge(&scan);
    for run in &scan.runs {
        for j in 1..run.len().saturating_sub(1) {
            let (left, mid, right) = (&run[j - 1], &run[j], &run[j + 1]);
            if !(mid.area >= left.area && mid.area >= right.area && (mid.area > left.area || mid.area > right.area)) {
                continue;
            }
            // A refused value inside the bracket ends this candidate, not the search.
            if let Ok((s, iterations)) = area_max(varied, left, mid, right) {
                candidates.push((s, (left.value, right.value), iterations));
            }
        }
    }
    if candidates.is_empty() {
        return Err(Box::new(Outcome::NoInteriorMaximum { edge: edge_best, low: scan.low, high: scan.high }));
    }
    candidates.sort_by(|p, q| q.0.area.partial_cmp(&p.0.area).unwrap_or(std::cmp::Ordering::Equal));
    let mut candidates = candidates.into_iter();
    let (best, bracket, iterations) = candidates.next().expect("a candidate");
    let larger_at_edge = (edge_best.area > best.area).then_some(edge_best);
    let others = candidates.map(|c| c.0.value).collect();
    Ok(Found { best, bracket, iterations, exact: true, neighbours: None, others, larger_at_edge })
}

fn area_count(scan: Scan) -> Searched<Found> {
    let edge_best = largest_at_an_edge(&scan);
    let mut best: Option<(&State, &State, &State)> = None;
    for run in &scan.runs {
        for j in 1..run.len().saturating_sub(1) {
            let (left, mid, right) = (&run[j - 1], &run[j], &run[j + 1]);
            if mid.area >= left.area && mid.area >= right.area && best.is_none_or(|b| mid.area > b.1.area) {
                best = Some((left, mid, right));
            }
        }
    }
    let Some((left, mid, right)) = best else {
        return Err(Box::new(Outcome::NoInteriorMaximum { edge: edge_best, low: scan.low, high: scan.high }));
    };
    let larger_at_edge = (edge_best.area > mid.area).then_some(edge_best);
    Ok(Found {
        best: mid.clone(),
        bracket: (left.value, right.value),
        iterations: 0,
        exact: false,
        neighbours: Some((left.clone(), right.clone())),
        others: Vec::new(),
        larger_at_edge,
    })
}

/// Tune `key` of `full` for `objective`, over `bounds` (checked by the caller: finite,
/// low < high, a count's holding a whole number) or the default scan; `keep_gap` moves
/// the spacing with the thickness. The key's value must be finite (an infinite pitch is
/// a pure torque, not a nearby value). Errors: the design as given cannot be evaluated.
pub fn tune(full: &FullDesign, key: &str, objective: Objective, bounds: Option<(f64, f64)>, keep_gap: bool) -> Result<Search> {
    let start = match value_of(full, key) {
        Some(Value::Number(x)) if x.is_finite() => x,
        _ => return Err(VbfError::model(format!("{key}: tune from a finite value"))),
    };
    let start_state = State::of(full, start)?;
    let mut varied = Varied::new(full, key, keep_gap)?;
    let found = match scan(&mut varied, start, bounds) {
        Err(outcome) => Err(outcome),
        Ok(scan) => match (objective, varied.is_count()) {
            (Objective::Margin(target), false) => margin_real(&mut varied, scan, start, target),
            (Objective::Margin(target), true) => margin_count(&varied, scan, start, target),
            (Objective::MaxArea, false) => area_real(&mut varied, scan),
            (Objective::MaxArea, true) => area_count(scan),
        },
    };
    let outcome = match found {
        Err(outcome) => *outcome,
        Ok(f) => {
            let design = varied.design(f.best.value)?;
            let changes = varied.changes(f.best.value);
            Outcome::Tuned(Box::new(Tuned {
                best: f.best,
                design,
                changes,
                bracket: f.bracket,
                iterations: f.iterations,
                exact: f.exact,
                neighbours: f.neighbours,
                others: f.others,
                larger_at_edge: f.larger_at_edge,
            }))
        }
    };
    Ok(Search { start: start_state, outcome, evaluations: varied.evaluations })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{analyze_design, AroundOptions};
    use crate::design::DEFAULT_VALUES;

    fn default_full() -> FullDesign {
        FullDesign::from_pairs(DEFAULT_VALUES.to_pairs()).unwrap()
    }

    fn tuned(search: Search) -> Tuned {
        match search.outcome {
            Outcome::Tuned(t) => *t,
            other => panic!("not tuned: {other:?}"),
        }
    }

    #[test]
    fn a_thickness_tuned_to_the_margin_hits_it() {
        let full = default_full();
        let search = tune(&full, "springs.leaf.thickness", Objective::Margin(0.08), None, false).unwrap();
        assert!((search.start.margin - 0.107106).abs() < 1e-6);
        let t = tuned(search);
        assert!((t.best.margin - 0.08).abs() < 1e-12, "{}", t.best.margin);
        assert!((t.best.value - 0.0038995780585).abs() < 1e-10 * 0.0039);
        assert!(t.bracket.0 <= t.best.value && t.best.value <= t.bracket.1 && t.iterations > 0 && t.exact);
        // The design returned is the one evaluated: its own working state is the best's.
        assert_eq!(State::of(&t.design, t.best.value).unwrap(), t.best);
        assert_eq!(t.changes, vec![("springs.leaf.thickness".to_string(), t.best.value)]);
    }

    #[test]
    fn keep_gap_moves_the_spacing_past_the_fixed_bound() {
        let full = default_full();
        let t = tuned(tune(&full, "springs.leaf.thickness", Objective::Margin(0.3), None, true).unwrap());
        assert!(t.best.value > 0.0045 && (t.best.margin - 0.3).abs() < 1e-9);
        assert_eq!(t.changes[1].0, "springs.leaf.spacing");
        assert!((t.changes[1].1 - t.best.value - 0.0005).abs() < 1e-12);
    }

    #[test]
    fn an_unreachable_margin_says_where_the_range_ends_and_why() {
        let full = default_full();
        let search = tune(&full, "springs.leaf.thickness", Objective::Margin(0.5), None, false).unwrap();
        let Outcome::Unreachable { low, high, reach } = search.outcome else { panic!("{:?}", search.outcome) };
        assert_eq!(low.limit, Limit::RangeEnd);
        assert!((low.value - 0.0004).abs() < 1e-15);
        // The edge bisected to 1e-12, said at the shortest refused decimal past it.
        assert!((high.value - 0.0045).abs() < 1e-14, "{}", high.value);
        assert_eq!(high.limit, Limit::Refused("springs.leaf.spacing = 0.0045: must be ≥ springs.leaf.thickness = 0.004501 (leaves cannot overlap)".into()));
        assert!((reach.lowest + 0.7469).abs() < 1e-4 && (reach.highest - 0.247).abs() < 5e-4);
    }

    #[test]
    fn the_largest_area_in_drive_frequency_is_the_resonance() {
        let full = default_full();
        let t = tuned(tune(&full, "drive.frequency_hz", Objective::MaxArea, None, false).unwrap());
        let peak = analyze_design(&full, AroundOptions { points: 72, fraction: 0.5 }).unwrap().resonance.frequency_hz;
        assert!((t.best.value - peak).abs() < 1e-9 * peak, "{} against {peak}", t.best.value);
        // A maximum: the area no larger a little either side.
        let mut varied = Varied::new(&full, "drive.frequency_hz", false).unwrap();
        for delta in [1e-6, 1e-3] {
            for x in [t.best.value * (1.0 - delta), t.best.value * (1.0 + delta)] {
                assert!(varied.state(x).unwrap().area <= t.best.area);
            }
        }
    }

    #[test]
    fn the_area_growing_to_an_end_has_no_interior_maximum() {
        let search = tune(&default_full(), "drive.amplitude", Objective::MaxArea, None, false).unwrap();
        let Outcome::NoInteriorMaximum { edge, high, .. } = search.outcome else { panic!("{:?}", search.outcome) };
        assert_eq!(high.limit, Limit::RangeEnd);
        assert!((edge.value - 2000.0).abs() < 1e-9);
    }

    #[test]
    fn counts_give_the_whole_numbers_either_side() {
        let full = default_full();
        let t = tuned(tune(&full, "springs.leaf.count", Objective::Margin(0.08), None, false).unwrap());
        let (a, b) = t.neighbours.clone().unwrap();
        assert_eq!((a.value, b.value, t.best.value), (3.0, 4.0, 4.0));
        assert!((a.margin - 0.08) * (b.margin - 0.08) < 0.0 && !t.exact);
        let search = tune(&full, "springs.leaf.count", Objective::Margin(20.0), None, false).unwrap();
        let Outcome::Unreachable { low, high, .. } = search.outcome else { panic!() };
        assert_eq!((low.value, low.limit, high.value, high.limit), (1.0, Limit::LeastCount, 40.0, Limit::RangeEnd));
    }

    #[test]
    fn a_range_of_refused_values_only_is_said_so() {
        let search = tune(&default_full(), "springs.leaf.thickness", Objective::Margin(0.08), Some((0.005, 0.01)), false).unwrap();
        let Outcome::NoValidValue { first_reason, refused, last } = search.outcome else { panic!() };
        assert!(first_reason.contains("must be ≥") && refused == 65 && last == 0.01, "{first_reason} {refused} {last}");
    }

    #[test]
    fn values_past_an_edge_are_quoted_round() {
        assert_eq!(past(0.004500000000000297, 0.0045, 4), 0.004501);
        assert_eq!(past(-90.00000000001, -89.99, 4), -90.01);
        assert_eq!(past(0.0, 1.0, 3), 0.0);
        assert_eq!(past(-0.0, 1.0, 3), 0.0);
        assert!(past(5e-324, 1.0, 3).is_finite());
    }
}
