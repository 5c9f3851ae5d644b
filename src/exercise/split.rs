//! Fast mode's second core: a helper thread that advances aircraft while the frame loop
//! does its other work and advances the rest.
//!
//! Why not a thread pool: on these machines a pool that sleeps between frames costs more
//! than it gains (rayon over two cores ran the 20-aircraft exercise at 65x real time
//! against 84x on one core: every frame paid a wake-up, and aircraft moved between
//! cores and caches). The helper here waits for the next frame by spinning, so handing
//! a frame over costs well under a microsecond, and the two threads claim aircraft from
//! the two ends of the list — the helper from the top down, the frame loop from the
//! bottom up once its own work for the frame (writing the last frame's records) is done
//! — until they meet. The split follows the load of each frame, and an aircraft stays on
//! one core for as long as the load does not shift. The helper only exists in `--fast`
//! runs, which are meant to use the machine fully.
//!
//! Each aircraft's advance reads and writes only that aircraft, so who advances it
//! changes no result: a run gives the same numbers on one core and on two (tested).

use std::cell::UnsafeCell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;

use crate::federate::entity::AircraftEntity;
use crate::sim::StepError;

/// One frame's work: the whole aircraft list, each aircraft's claim flag and result slot.
#[derive(Clone, Copy)]
struct Job {
    entities: *mut AircraftEntity,
    claimed: *const AtomicBool,
    results: *mut Option<StepError>,
    len: usize,
    frame_dt_s: f64,
    now_ns: i64,
}

impl Job {
    /// Claims aircraft `i` (true: this thread advances it).
    ///
    /// # Safety
    /// `i < len`, and the job's buffers are alive (see [`Shared`]).
    unsafe fn claim(&self, i: usize) -> bool {
        // SAFETY: `i < len` and `claimed` has `len` flags.
        !unsafe { &*self.claimed.add(i) }.swap(true, Ordering::AcqRel)
    }

    /// Advances aircraft `i`, which this thread has claimed.
    ///
    /// # Safety
    /// `i < len`, the job's buffers are alive, and this thread won [`Self::claim`] for
    /// `i` (so no other reference to aircraft `i` or its result slot exists).
    unsafe fn advance(&self, i: usize) {
        // SAFETY: as documented: exclusive access to element `i` of both buffers.
        let (e, r) = unsafe { (&mut *self.entities.add(i), &mut *self.results.add(i)) };
        *r = e.advance(self.frame_dt_s, self.now_ns).err();
    }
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
// only read by the helper between seeing a new generation and publishing `finished`. The
// buffers it points to stay borrowed by the frame loop until `finished` says the helper
// is done with them, and each aircraft is touched only by the thread that claimed it.
// `AircraftEntity` and `StepError` are Send.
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
    claimed: Vec<AtomicBool>,
    results: Vec<Option<StepError>>,
    /// Aircraft-frames the helper advanced.
    helper_aircraft_frames: u64,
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
            claimed: Vec::new(),
            results: Vec::new(),
            helper_aircraft_frames: 0,
        })
    }

    /// Advances every aircraft over one frame (as [`AircraftEntity::advance`]), with the
    /// helper thread, after running `extra` on this thread; returns each aircraft's
    /// error, in order, and what `extra` returned.
    pub fn advance_with<R>(
        &mut self,
        entities: &mut [AircraftEntity],
        frame_dt_s: f64,
        now_ns: i64,
        extra: impl FnOnce() -> R,
    ) -> (Vec<Option<StepError>>, R) {
        let n = entities.len();
        self.claimed.clear();
        self.claimed.resize_with(n, || AtomicBool::new(false));
        self.results.clear();
        self.results.resize_with(n, || None);
        let job = Job {
            entities: entities.as_mut_ptr(),
            claimed: self.claimed.as_ptr(),
            results: self.results.as_mut_ptr(),
            len: n,
            frame_dt_s,
            now_ns,
        };
        // SAFETY (see `Shared`): the helper is idle (it finished the last generation).
        unsafe {
            *self.shared.job.get() = Some(job);
        }
        self.generation += 1;
        self.shared
            .generation
            .store(self.generation, Ordering::Release);
        // From here until the helper is done, the aircraft are reached only through
        // `job`. Wait for the helper even if something here panics, so that it never
        // works on buffers the caller no longer holds.
        let wait = WaitForHelper {
            shared: &self.shared,
            generation: self.generation,
        };
        let r = extra();
        let mut mine = n;
        for i in 0..n {
            // SAFETY: i < n; the buffers live until `wait` is dropped below; advance
            // only what this thread claimed. The helper claims from the top down, so
            // the first aircraft it already holds marks where the two met.
            unsafe {
                if !job.claim(i) {
                    mine = i;
                    break;
                }
                job.advance(i);
            }
        }
        drop(wait);
        self.helper_aircraft_frames += (n - mine) as u64;
        if self.shared.panicked.load(Ordering::Acquire) {
            panic!("the fast-mode helper thread panicked while advancing aircraft");
        }
        (std::mem::take(&mut self.results), r)
    }

    /// Aircraft-frames the helper thread has advanced so far.
    pub fn helper_aircraft_frames(&self) -> u64 {
        self.helper_aircraft_frames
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
        // Spin for the next frame; yield the core now and then (the end of the run, a
        // slow script).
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
                for i in (0..job.len).rev() {
                    // SAFETY: i < len; the frame loop keeps the buffers alive until
                    // `finished`; advance only what this thread claimed.
                    unsafe {
                        if !job.claim(i) {
                            break;
                        }
                        job.advance(i);
                    }
                }
            }));
            if run.is_err() {
                shared.panicked.store(true, Ordering::Release);
            }
        }
        shared.finished.store(generation, Ordering::Release);
    }
}
