//! Freed memory kept for reuse rather than handed back to the system.
//!
//! Every stage allocates and frees buffers of the same large sizes again
//! and again: the trajectory writer's columns per batch (2¹⁶ rows, 512 KiB
//! a column), Parquet's pages, the reader's decoded row groups. glibc's
//! allocator gives blocks above its mmap threshold (128 KiB, raised as
//! such blocks are freed) back with `munmap`, and trims the heap's top
//! when more than its trim threshold is free, so the next batch faults
//! the same pages in again, zeroed by the kernel. One fig3 stage (an
//! N = 38, 32-member ensemble over 1 s, 2 GB of samples written and read
//! back) took 3·10⁵ page faults that way, about a second of system time
//! on a 2-vCPU virtual machine (docs/benchmarks.md).
//!
//! [`keep_freed_memory`] sets the mmap threshold to its largest value
//! (32 MiB on 64-bit) and the trim threshold to 1 GiB, so that freed
//! blocks stay in the process for the next batch. A process's footprint
//! is then its peak, which it reached anyway. Elsewhere than on glibc it
//! does nothing.

/// The largest mmap threshold glibc accepts on 64-bit (its
/// `DEFAULT_MMAP_THRESHOLD_MAX`, half its heap size).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const MMAP_THRESHOLD: libc::c_int = 32 << 20;

/// Free memory at the heap's top kept rather than trimmed.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const TRIM_THRESHOLD: libc::c_int = 1 << 30;

/// Keeps freed memory for reuse (the module doc). Called once, first
/// thing, by [`crate::cli::main`].
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets the allocator's parameters, under the
    // allocator's own lock. A refusal (0) leaves glibc's defaults, which
    // are correct, only slower.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD);
        libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD);
    }
}

#[cfg(all(test, target_os = "linux", target_env = "gnu"))]
mod tests {
    use super::*;

    /// Minor page faults of the calling thread so far.
    fn thread_faults() -> i64 {
        // SAFETY: getrusage fills the struct it is given.
        unsafe {
            let mut usage: libc::rusage = std::mem::zeroed();
            assert_eq!(libc::getrusage(libc::RUSAGE_THREAD, &mut usage), 0);
            usage.ru_minflt
        }
    }

    /// Twenty blocks of 1 MiB written and freed, ten times over, as a
    /// writer's batches are: with glibc's defaults the freed top of the
    /// heap is trimmed every round and faulted in again (about 5 120
    /// faults a round); kept, the rounds after the first reuse it.
    #[test]
    fn freed_blocks_are_reused_without_faulting_them_in_again() {
        keep_freed_memory();
        let faults = std::thread::spawn(|| {
            let round = || {
                let blocks: Vec<Vec<u8>> = (0..20).map(|i| vec![i as u8 | 1; 1 << 20]).collect();
                std::hint::black_box(&blocks);
            };
            round();
            let before = thread_faults();
            for _ in 0..10 {
                round();
            }
            thread_faults() - before
        })
        .join()
        .unwrap();
        // 10 rounds × 20 MiB are 51 200 pages; a tenth of that is slack
        // for the thread's own small allocations.
        assert!(faults < 5_120, "{faults} page faults in 10 rounds");
    }
}
