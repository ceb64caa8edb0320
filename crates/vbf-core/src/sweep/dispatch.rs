//! How a kernel's jobs run: over the rayon pool or on the calling thread, each compiled
//! for the widest vector instructions the CPU has.

use super::lanes::{LaneGroup, P};
use rayon::prelude::*;

/// Points per rayon task.
pub const JOB: usize = 8192;

/// Runs `run(j, job)` for every job: in the rayon pool, or on the calling thread when
/// the pool has one thread or there is one job. Handing such work to a pool worker and
/// waiting for it gains no parallelism but costs the hand-over both ways, and the
/// worker's core does not have in its cache the inputs the caller has just written.
/// With more threads the caller waits while the pool runs the jobs: the pool has a
/// thread per core, so a caller taking part beside them would share a core with one.
pub(super) fn run_jobs<T: Send>(jobs: Vec<T>, run: impl Fn(usize, T) + Sync) {
    if rayon::current_num_threads() <= 1 || jobs.len() <= 1 {
        for (j, job) in jobs.into_iter().enumerate() {
            run(j, job);
        }
    } else {
        jobs.into_par_iter().enumerate().for_each(|(j, job)| run(j, job));
    }
}

/// The widest vector instructions this CPU has, detected once per kernel call.
#[derive(Debug, Clone, Copy)]
pub(super) enum Features {
    #[cfg(target_arch = "x86_64")]
    Avx512,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    Baseline,
}

impl Features {
    pub(super) fn detect() -> Features {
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
    pub(super) fn run<J: Job>(self, job: J) {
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
pub(super) trait Job {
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
