//! The processor's compute ceilings for the roofline of benches/bench_sweep.py: how
//! many vector fused multiply-adds, and how many vector divisions and square roots,
//! it completes per second, with the instructions the sweep kernels use (AVX-512
//! where the CPU has it, as `vbf_core::sweep` picks them), on 1 … THREADS threads.
//!
//!     cargo run --release -p vbf-core --example machine_peak -- [THREADS]
//!
//! prints one JSON object per thread count:
//! `{"threads": 1, "isa": "avx512", "flops": …, "divsqrt": …}`, with `flops` in
//! floating-point operations per second (a fused multiply-add counts 2) and `divsqrt`
//! in divisions and square roots per second (per lane).
//!
//! Why not numba: its loops are compiled for 256-bit vectors and, written as a user
//! writes them, reach a fraction of the multiply-add peak (16 dependent steps per
//! element: 25 Gflop/s on one core of the development VM, 52 with contraction into
//! fused multiply-adds, where this measures 104), so a roofline built on them put the
//! ceiling below what the processor does. The chains here are independent (12
//! accumulators of 8 lanes: more than the latency, 4 cycles, times the 2 units) and
//! stay near 1, so that no subnormal number slows them down. With AVX2 those 24
//! registers' worth of accumulators spill out of its 16 registers (29 Gflop/s on one
//! core of an AMD EPYC, Zen 3), and fewer chains the compiler left scalar: there the
//! multiply-adds are written as AVX2 instructions on 10 registers ([`fma_avx2`]).

use std::hint::black_box;
use std::time::Instant;

const LANES: usize = 8;
/// Independent multiply-add chains: the latency (4 cycles) times the units (2), and some.
const FMA_CHAINS: usize = 12;
/// Independent division and square-root chains.
const DIV_CHAINS: usize = 8;

/// `reps` steps of `step` on every lane of `C` independent chains started near 1;
/// returns their sum, so that the work is not optimised away.
#[inline(always)]
fn chains<const C: usize>(reps: usize, step: impl Fn(f64) -> f64) -> f64 {
    let mut acc = [[0.0f64; LANES]; C];
    for (c, chain) in acc.iter_mut().enumerate() {
        for (l, x) in chain.iter_mut().enumerate() {
            *x = 1.0 + (c * LANES + l) as f64 * 1.0e-3;
        }
    }
    for _ in 0..reps {
        for chain in acc.iter_mut() {
            for x in chain.iter_mut() {
                *x = step(*x);
            }
        }
    }
    acc.iter().flatten().sum()
}

/// A measured loop: `reps` steps of its chains. `steps` is `#[inline(always)]` in each,
/// so that it is compiled into the `run_*` functions below with their instruction sets
/// (the pattern of `vbf_core::sweep`'s `Job`; a closure handed to one generic function
/// would be compiled on its own, without them, and run scalar).
trait Kernel: Copy {
    fn steps(self, reps: usize) -> f64;
}

/// x ← x·m + a: a fused multiply-add, fixed point 1 (the values stay normal).
#[derive(Clone, Copy)]
struct Fma;

impl Kernel for Fma {
    #[inline(always)]
    fn steps(self, reps: usize) -> f64 {
        let (m, a) = (black_box(0.999_999_f64), black_box(1.0e-6_f64));
        chains::<FMA_CHAINS>(reps, |x| x.mul_add(m, a))
    }
}

/// x ← √(q / x): a division and a square root, fixed point near 1.
#[derive(Clone, Copy)]
struct DivSqrt;

impl Kernel for DivSqrt {
    #[inline(always)]
    fn steps(self, reps: usize) -> f64 {
        let q = black_box(1.000_000_1_f64);
        chains::<DIV_CHAINS>(reps, |x| (q / x).sqrt())
    }
}

#[derive(Clone, Copy)]
enum Isa {
    #[cfg(target_arch = "x86_64")]
    Avx512,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    Baseline,
}

impl Isa {
    /// The same choice as `vbf_core::sweep`'s kernels make.
    fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("avx512dq") && is_x86_feature_detected!("avx512vl") {
                return Isa::Avx512;
            }
            if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
                return Isa::Avx2;
            }
        }
        Isa::Baseline
    }

    fn name(self) -> &'static str {
        match self {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => "avx512",
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => "avx2",
            Isa::Baseline => "baseline",
        }
    }

    /// `kernel`'s steps compiled for this instruction set.
    fn run<K: Kernel>(self, kernel: K, reps: usize) -> f64 {
        match self {
            // SAFETY: `detect` returns these variants only when the CPU has the features.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => unsafe { run_avx512(kernel, reps) },
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { run_avx2(kernel, reps) },
            Isa::Baseline => kernel.steps(reps),
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
unsafe fn run_avx512<K: Kernel>(kernel: K, reps: usize) -> f64 {
    kernel.steps(reps)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2<K: Kernel>(kernel: K, reps: usize) -> f64 {
    kernel.steps(reps)
}

/// AVX2 multiply-add chains in registers: 10 accumulators of 4 lanes (as [`Fma`]'s
/// steps, `FMA_AVX2_LANES` lanes in all).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn fma_avx2(reps: usize) -> f64 {
    use std::arch::x86_64::*;
    let (m, a) = (_mm256_set1_pd(black_box(0.999_999)), _mm256_set1_pd(black_box(1.0e-6)));
    let mut acc: [__m256d; 10] = std::array::from_fn(|c| _mm256_set1_pd(1.0 + c as f64 * 1.0e-3));
    for _ in 0..reps {
        for x in acc.iter_mut() {
            *x = _mm256_fmadd_pd(*x, m, a);
        }
    }
    let mut lanes = [0.0; 4];
    let sum = acc.iter().fold(_mm256_setzero_pd(), |s, &x| _mm256_add_pd(s, x));
    _mm256_storeu_pd(lanes.as_mut_ptr(), sum);
    lanes.iter().sum()
}

#[cfg(target_arch = "x86_64")]
const FMA_AVX2_LANES: usize = 40;

/// Operations per second of `run(reps)` on `threads` threads at once (each `reps`
/// steps of `ops_per_step` operations): the best of 5 runs.
fn rate(threads: usize, reps: usize, ops_per_step: f64, run: impl Fn(usize) -> f64 + Sync) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        std::thread::scope(|s| {
            for _ in 0..threads {
                s.spawn(|| black_box(run(reps)));
            }
        });
        best = best.min(t.elapsed().as_secs_f64());
    }
    threads as f64 * reps as f64 * ops_per_step / best
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let max_threads: usize = std::env::args().nth(1).map(|s| s.parse()).transpose()?.unwrap_or(1);
    let isa = Isa::detect();
    for threads in 1..=max_threads {
        let flops = match isa {
            // SAFETY: `detect` found AVX2 and FMA.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => rate(threads, 100_000_000, (FMA_AVX2_LANES * 2) as f64, |r| unsafe { fma_avx2(r) }),
            _ => rate(threads, 100_000_000, (FMA_CHAINS * LANES * 2) as f64, |r| isa.run(Fma, r)),
        };
        let divsqrt = rate(threads, 1_000_000, (DIV_CHAINS * LANES * 2) as f64, |r| isa.run(DivSqrt, r));
        println!("{{\"threads\": {threads}, \"isa\": \"{}\", \"flops\": {flops:.4e}, \"divsqrt\": {divsqrt:.4e}}}", isa.name());
    }
    Ok(())
}
