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
//! Between frames the frame loop can also lend the helper one piece of **side work**
//! ([`FrameSplitter::lend`], [`FrameSplitter::reclaim`]): fast mode lends it the writing
//! of the last frame's records, so that the recording is compressed and the CSV rows
//! are formatted while the frame loop runs the scripts and keeps its books, the part of
//! a frame that is not split (each aircraft's records are made by whichever thread
//! advanced it). The helper does lent work before it claims
//! aircraft, so side work left over when the next frame starts delays only the
//! helper's share of the aircraft, and the two-ended claiming rebalances the rest.
//!
//! Each aircraft's advance reads and writes only that aircraft, so who advances it
//! changes no result: a run gives the same numbers on one core and on two (tested).
//! Side work is owned by whoever holds it (it moves through a mutex), so it is never
//! reached from both threads.

use std::cell::UnsafeCell;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;

use crate::federate::entity::{AircraftEntity, FrameRecords};
use crate::sim::StepError;

/// One frame's work: the whole aircraft list, each aircraft's claim flag and result slot.
#[derive(Clone, Copy)]
struct Job {
    entities: *mut AircraftEntity,
    claimed: *const AtomicBool,
    results: *mut Outcome,
    len: usize,
    frame_dt_s: f64,
    now_ns: i64,
    row: bool,
}

/// What a frame did with one aircraft: its records, or the error of its step.
pub type Outcome = Option<Result<FrameRecords, StepError>>;

impl Job {
    /// Claims aircraft `i` (true: this thread advances it).
    ///
    /// # Safety
    /// `i < len`, and the job's buffers are alive (see [`Shared`]).
    unsafe fn claim(&self, i: usize) -> bool {
        // SAFETY: `i < len` and `claimed` has `len` flags.
        !unsafe { &*self.claimed.add(i) }.swap(true, Ordering::AcqRel)
    }

    /// Advances aircraft `i`, which this thread has claimed, and makes its records.
    ///
    /// # Safety
    /// `i < len`, the job's buffers are alive, and this thread won [`Self::claim`] for
    /// `i` (so no other reference to aircraft `i` or its result slot exists).
    unsafe fn advance(&self, i: usize) {
        // SAFETY: as documented: exclusive access to element `i` of both buffers.
        let (e, r) = unsafe { (&mut *self.entities.add(i), &mut *self.results.add(i)) };
        *r = Some(e.advance_and_record(self.frame_dt_s, self.now_ns, self.row));
    }
}

/// Work the frame loop can lend the helper between frames.
pub trait SideWork: Send + 'static {
    /// Does the work (on the helper thread).
    fn run(&mut self);
}

/// Where lent side work is.
enum SideSlot<W> {
    /// Nothing lent.
    Empty,
    /// Lent, not yet started.
    Lent(W),
    /// Done, waiting to be reclaimed.
    Done(W),
}

struct Shared<W> {
    /// Incremented by the frame loop to hand over a job.
    generation: AtomicU64,
    /// Set to the job's generation by the helper when it is done with it.
    finished: AtomicU64,
    /// The generation the helper may still enter (0: none). Whoever takes it first (by
    /// compare-exchange to 0) decides: the helper, which then works on the job and
    /// publishes `finished`, or the frame loop, which then knows the helper never
    /// touches this job (it was busy with side work while the frame loop advanced every
    /// aircraft) and need not wait for it.
    open: AtomicU64,
    /// The helper panicked (the frame loop re-raises it).
    panicked: AtomicBool,
    stop: AtomicBool,
    /// Written by the frame loop before it increments `generation`, read by the helper
    /// after it sees the increment (release/acquire on `generation`).
    job: UnsafeCell<Option<Job>>,
    /// Side work: set when some is lent (the helper's cheap check), cleared by the helper
    /// when it takes it.
    side_lent: AtomicBool,
    /// Set by the helper when it has put finished side work back.
    side_done: AtomicBool,
    side: Mutex<SideSlot<W>>,
}

impl<W> Shared<W> {
    fn side(&self) -> MutexGuard<'_, SideSlot<W>> {
        // A panic while the lock is held cannot leave the slot half-written (it holds
        // a whole value at every point), so a poisoned lock is still usable.
        self.side.lock().unwrap_or_else(|p| p.into_inner())
    }
}

// SAFETY: `job` is only written by the frame loop while the helper is out of every job:
// before the generation it will read is published, after it has finished the previous
// one, or after the frame loop closed the previous one (`open`) before the helper entered
// it, which it then never does. The helper reads `job` only after entering (winning
// `open`) and until it publishes `finished`. The buffers the job points to stay borrowed
// by the frame loop until the helper has finished or the job was closed, and each
// aircraft is touched only by the thread that claimed it.
// `AircraftEntity` and `StepError` are Send; side work is `Send` and moves through a
// mutex.
unsafe impl<W: Send> Sync for Shared<W> {}
unsafe impl<W: Send> Send for Shared<W> {}

const fn assert_send<T: Send>() {}
const _: () = assert_send::<AircraftEntity>();
const _: () = assert_send::<StepError>();
const _: () = assert_send::<FrameRecords>();

/// The helper thread and its hand-over slot (see the module docs).
pub struct FrameSplitter<W: SideWork> {
    shared: Arc<Shared<W>>,
    thread: Option<JoinHandle<()>>,
    generation: u64,
    claimed: Vec<AtomicBool>,
    results: Vec<Outcome>,
    /// Aircraft-frames the helper advanced.
    helper_aircraft_frames: u64,
    /// Side work is out (lent and not yet reclaimed).
    lent: bool,
}

impl<W: SideWork> FrameSplitter<W> {
    /// Starts the helper thread.
    pub fn start() -> std::io::Result<Self> {
        let shared = Arc::new(Shared {
            generation: AtomicU64::new(0),
            finished: AtomicU64::new(0),
            open: AtomicU64::new(0),
            panicked: AtomicBool::new(false),
            stop: AtomicBool::new(false),
            job: UnsafeCell::new(None),
            side_lent: AtomicBool::new(false),
            side_done: AtomicBool::new(false),
            side: Mutex::new(SideSlot::Empty),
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
            lent: false,
        })
    }

    /// Advances every aircraft over one frame and makes its records (as
    /// [`AircraftEntity::advance_and_record`]), with the helper thread; returns each
    /// aircraft's outcome, in order (every one is `Some`). The helper first finishes any
    /// side work it holds.
    pub fn advance(
        &mut self,
        entities: &mut [AircraftEntity],
        frame_dt_s: f64,
        now_ns: i64,
        row: bool,
    ) -> Vec<Outcome> {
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
            row,
        };
        // SAFETY (see `Shared`): the helper is out of the last job (it finished it, or
        // the frame loop closed it before the helper entered).
        unsafe {
            *self.shared.job.get() = Some(job);
        }
        self.generation += 1;
        self.shared.open.store(self.generation, Ordering::Release);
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
        std::mem::take(&mut self.results)
    }

    /// Lends `work` to the helper, which runs it as soon as it is free (before it claims
    /// aircraft in the next frame). Anything lent before must have been reclaimed.
    pub fn lend(&mut self, work: W) {
        assert!(!self.lent, "aerofed internal bug: side work lent twice");
        *self.shared.side() = SideSlot::Lent(work);
        self.shared.side_done.store(false, Ordering::Release);
        self.shared.side_lent.store(true, Ordering::Release);
        self.lent = true;
    }

    /// Whether side work is out (lent and not yet reclaimed).
    pub fn is_lent(&self) -> bool {
        self.lent
    }

    /// Takes the lent side work back if it is done; `None` when nothing is lent or it is
    /// not done yet.
    pub fn try_reclaim(&mut self) -> Option<W> {
        if self.lent && self.shared.side_done.load(Ordering::Acquire) {
            self.reclaim()
        } else {
            None
        }
    }

    /// Waits for the lent side work to be done and takes it back; `None` when nothing
    /// is lent. Re-raises a panic of the helper.
    pub fn reclaim(&mut self) -> Option<W> {
        if !self.lent {
            return None;
        }
        while !self.shared.side_done.load(Ordering::Acquire) {
            std::hint::spin_loop();
        }
        if self.shared.panicked.load(Ordering::Acquire) {
            panic!("the fast-mode helper thread panicked");
        }
        self.lent = false;
        let taken = std::mem::replace(&mut *self.shared.side(), SideSlot::Empty);
        match taken {
            SideSlot::Done(w) => Some(w),
            SideSlot::Lent(_) | SideSlot::Empty => {
                unreachable!("aerofed internal bug: side work marked done but not there")
            }
        }
    }

    /// Aircraft-frames the helper thread has advanced so far.
    pub fn helper_aircraft_frames(&self) -> u64 {
        self.helper_aircraft_frames
    }
}

struct WaitForHelper<'a, W> {
    shared: &'a Shared<W>,
    generation: u64,
}

impl<W> Drop for WaitForHelper<'_, W> {
    fn drop(&mut self) {
        // Closing the job before the helper entered it means it never will.
        let closed = self.shared.open.compare_exchange(
            self.generation,
            0,
            Ordering::AcqRel,
            Ordering::Acquire,
        );
        if closed.is_ok() {
            return;
        }
        while self.shared.finished.load(Ordering::Acquire) != self.generation {
            std::hint::spin_loop();
        }
    }
}

impl<W: SideWork> Drop for FrameSplitter<W> {
    /// Stops the helper once it has done any side work it holds (side work not
    /// reclaimed is dropped with the splitter).
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn helper<W: SideWork>(shared: &Shared<W>) {
    let mut seen = 0u64;
    let mut spins = 0u32;
    loop {
        // Side work first: it is older than any frame handed over after it.
        if shared.side_lent.load(Ordering::Acquire) {
            run_side(shared);
            continue;
        }
        let generation = shared.generation.load(Ordering::Acquire);
        if generation != seen {
            seen = generation;
            // Enter the job unless the frame loop has closed it (it advanced every
            // aircraft while this thread was busy with side work).
            let entered =
                shared
                    .open
                    .compare_exchange(generation, 0, Ordering::AcqRel, Ordering::Acquire);
            if entered.is_ok() {
                run_job(shared);
                shared.finished.store(generation, Ordering::Release);
            }
            spins = 0;
            continue;
        }
        if shared.stop.load(Ordering::Acquire) {
            return;
        }
        // Spin for the next frame; yield the core now and then (the end of the run, a
        // slow script).
        spins = spins.wrapping_add(1);
        if spins % 4096 == 0 {
            std::thread::yield_now();
        } else {
            std::hint::spin_loop();
        }
    }
}

/// Advances aircraft of the current job from the top down until it meets the frame loop.
fn run_job<W>(shared: &Shared<W>) {
    // SAFETY (see `Shared`): the job was written before `generation` was released.
    let Some(job) = (unsafe { *shared.job.get() }) else {
        return;
    };
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        for i in (0..job.len).rev() {
            // SAFETY: i < len; the frame loop keeps the buffers alive until `finished`;
            // advance only what this thread claimed.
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

/// Takes the lent side work, runs it and puts it back as done.
fn run_side<W: SideWork>(shared: &Shared<W>) {
    let taken = {
        let mut slot = shared.side();
        match std::mem::replace(&mut *slot, SideSlot::Empty) {
            SideSlot::Lent(w) => Some(w),
            other => {
                *slot = other;
                None
            }
        }
    };
    shared.side_lent.store(false, Ordering::Release);
    let Some(mut w) = taken else {
        return;
    };
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| w.run()));
    if run.is_err() {
        shared.panicked.store(true, Ordering::Release);
    }
    *shared.side() = SideSlot::Done(w);
    shared.side_done.store(true, Ordering::Release);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Side work that holds the helper until released, counting its runs.
    struct Held {
        release: Arc<AtomicBool>,
        runs: usize,
        thread: Option<std::thread::ThreadId>,
    }

    impl SideWork for Held {
        fn run(&mut self) {
            while !self.release.load(Ordering::Acquire) {
                std::hint::spin_loop();
            }
            self.runs += 1;
            self.thread = Some(std::thread::current().id());
        }
    }

    /// Lent work runs once, on the helper; it is not handed back before it is done, and
    /// it can be lent again after it came back.
    #[test]
    fn side_work_runs_on_the_helper_and_comes_back_done() {
        let mut s = FrameSplitter::<Held>::start().unwrap();
        let release = Arc::new(AtomicBool::new(false));
        assert!(s.reclaim().is_none() && !s.is_lent());
        s.lend(Held {
            release: release.clone(),
            runs: 0,
            thread: None,
        });
        assert!(s.is_lent());
        for _ in 0..1000 {
            assert!(s.try_reclaim().is_none(), "handed back before it was done");
        }
        release.store(true, Ordering::Release);
        let w = s.reclaim().unwrap();
        assert_eq!(w.runs, 1);
        assert_ne!(w.thread, Some(std::thread::current().id()));
        assert!(!s.is_lent());
        s.lend(w);
        let w = s.reclaim().unwrap();
        assert_eq!(w.runs, 2);
    }
}
