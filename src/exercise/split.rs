//! Fast mode's second core: a helper thread that advances one part of the aircraft while
//! the frame loop advances the other.
//!
//! Why not a thread pool: on these machines a pool that sleeps between frames costs more
//! than it gains (rayon over two cores ran the 20-aircraft exercise at 65x real time
//! against 84x on one core: every frame paid a wake-up, and aircraft moved between
//! cores and caches). The helper here keeps the same aircraft every frame (the upper
//! half of the list) and waits for the next frame by spinning, so handing a frame over
//! costs well under a microsecond. It only exists in `--fast` runs, which are meant to
//! use the machine fully.
//!
//! Each aircraft's advance reads and writes only that aircraft, so the split changes no
//! result: a run gives the same numbers with and without it (tested).

use std::cell::UnsafeCell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;

use crate::federate::entity::AircraftEntity;
use crate::sim::StepError;

/// One frame's work for the helper: a part of the aircraft list and where its results go.
#[derive(Clone, Copy)]
struct Job {
    entities: *mut AircraftEntity,
    results: *mut Option<StepError>,
    len: usize,
    frame_dt_s: f64,
    now_ns: i64,
}

struct Shared {
    /// Incremented by the frame loop to hand over a job.
    generation: AtomicU64,
    /// Set to the job's generation by the helper when it is done with it.
    finished: AtomicU64,
    /// The helper panicked (the frame loop re-raises it).
    panicked: AtomicBool,
    stop: AtomicBool,
    /// Written by the frame loop before it increments `generation`, read by the helper
    /// after it sees the increment (release/acquire on `generation`).
    job: UnsafeCell<Option<Job>>,
}

// SAFETY: `job` is only written by the frame loop while the helper is idle (before the
// generation it will read is published, or after it has finished the previous one) and
// only read by the helper between seeing a new generation and publishing `finished`; the
// pointers in it refer to aircraft and results that the frame loop keeps borrowed until
// `finished` says the helper is done with them. `AircraftEntity` and `StepError` are Send.
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

const fn assert_send<T: Send>() {}
const _: () = assert_send::<AircraftEntity>();
const _: () = assert_send::<StepError>();

/// The helper thread and its hand-over slot (see the module docs).
pub struct FrameSplitter {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    generation: u64,
    results: Vec<Option<StepError>>,
}

impl FrameSplitter {
    /// Starts the helper thread.
    pub fn start() -> std::io::Result<Self> {
        let shared = Arc::new(Shared {
            generation: AtomicU64::new(0),
            finished: AtomicU64::new(0),
            panicked: AtomicBool::new(false),
            stop: AtomicBool::new(false),
            job: UnsafeCell::new(None),
        });
        let s = shared.clone();
        let thread = std::thread::Builder::new()
            .name("aerofed-fast-helper".into())
            .spawn(move || helper(&s))?;
        Ok(Self {
            shared,
            thread: Some(thread),
            generation: 0,
            results: Vec::new(),
        })
    }

    /// Advances every aircraft over one frame (as [`AircraftEntity::advance`]), the
    /// upper half on the helper thread; returns each aircraft's error, in order.
    pub fn advance(
        &mut self,
        entities: &mut [AircraftEntity],
        frame_dt_s: f64,
        now_ns: i64,
    ) -> Vec<Option<StepError>> {
        let split = entities.len().div_ceil(2);
        let (mine, theirs) = entities.split_at_mut(split);
        self.results.clear();
        self.results.resize_with(theirs.len(), || None);
        // SAFETY (see `Shared`): the helper is idle (it finished the last generation).
        unsafe {
            *self.shared.job.get() = Some(Job {
                entities: theirs.as_mut_ptr(),
                results: self.results.as_mut_ptr(),
                len: theirs.len(),
                frame_dt_s,
                now_ns,
            });
        }
        self.generation += 1;
        self.shared
            .generation
            .store(self.generation, Ordering::Release);
        // Wait for the helper even if an advance here panics, so that it never works
        // on aircraft the caller no longer holds.
        let wait = WaitForHelper {
            shared: &self.shared,
            generation: self.generation,
        };
        let mut out: Vec<Option<StepError>> = mine
            .iter_mut()
            .map(|e| e.advance(frame_dt_s, now_ns).err())
            .collect();
        drop(wait);
        if self.shared.panicked.load(Ordering::Acquire) {
            panic!("the fast-mode helper thread panicked while advancing aircraft");
        }
        out.append(&mut self.results);
        out
    }
}

struct WaitForHelper<'a> {
    shared: &'a Shared,
    generation: u64,
}

impl Drop for WaitForHelper<'_> {
    fn drop(&mut self) {
        while self.shared.finished.load(Ordering::Acquire) != self.generation {
            std::hint::spin_loop();
        }
    }
}

impl Drop for FrameSplitter {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn helper(shared: &Shared) {
    let mut seen = 0u64;
    loop {
        // Spin for the next frame; yield the core now and then, and when the frame loop
        // is slow to come back (the end of the run, a slow script).
        let mut spins = 0u32;
        let generation = loop {
            let g = shared.generation.load(Ordering::Acquire);
            if g != seen {
                break g;
            }
            if shared.stop.load(Ordering::Acquire) {
                return;
            }
            spins = spins.wrapping_add(1);
            if spins % 4096 == 0 {
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        };
        seen = generation;
        // SAFETY (see `Shared`): the job was written before `generation` was released.
        let job = unsafe { *shared.job.get() };
        if let Some(job) = job {
            let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                for i in 0..job.len {
                    // SAFETY: indices below `len` of the helper's part, which the frame
                    // loop does not touch until `finished` is published.
                    let (e, r) = unsafe { (&mut *job.entities.add(i), &mut *job.results.add(i)) };
                    *r = e.advance(job.frame_dt_s, job.now_ns).err();
                }
            }));
            if run.is_err() {
                shared.panicked.store(true, Ordering::Release);
            }
        }
        shared.finished.store(generation, Ordering::Release);
    }
}
