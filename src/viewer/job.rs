//! Render job control: one background render at a time, cancelled and restarted on any change.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::render::{self, Film, PreparedScene, Progress, RayStats, RenderError, RenderOptions};
use crate::scene::Scene;

/// Called from render threads after each film publication (the viewer asks for a repaint).
pub type Notify = Arc<dyn Fn() + Send + Sync>;

/// What a job has done so far; shared between its thread and the UI.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Status {
    /// Rays traced so far.
    pub rays_done: u64,
    /// Pixels finished.
    pub pixels_done: u64,
    /// Pixels in the image.
    pub pixels_total: u64,
    /// Time from the start of the job to its first film publication.
    pub first_update: Option<Duration>,
    /// Time from the start to the latest report (to the end once finished).
    pub elapsed: Duration,
    /// Set once the render returned: its ray counts, or why it stopped.
    pub outcome: Option<Result<RayStats, RenderError>>,
}

impl Status {
    /// Whether the render returned (finished, cancelled or failed).
    pub fn is_done(&self) -> bool {
        self.outcome.is_some()
    }

    /// Whether the image is complete.
    pub fn is_complete(&self) -> bool {
        matches!(self.outcome, Some(Ok(_)))
    }

    /// Rays per second over the job so far.
    pub fn rays_per_second(&self) -> f64 {
        let s = self.elapsed.as_secs_f64();
        if s > 0.0 {
            self.rays_done as f64 / s
        } else {
            0.0
        }
    }

    /// The status line: "100% · 1.2 Mrays · 6.3 Mrays/s · 190 ms".
    pub fn line(&self) -> String {
        let percent = (100 * self.pixels_done)
            .checked_div(self.pixels_total)
            .unwrap_or(0);
        let state = match &self.outcome {
            None => "rendering",
            Some(Ok(_)) => "done",
            Some(Err(RenderError::Cancelled)) => "cancelled",
            Some(Err(_)) => "failed",
        };
        let mut line = format!(
            "{state} {percent}% · {:.2} Mrays · {:.1} Mrays/s · {:.0} ms",
            self.rays_done as f64 / 1e6,
            self.rays_per_second() / 1e6,
            self.elapsed.as_secs_f64() * 1e3
        );
        if let Some(first) = self.first_update {
            line.push_str(&format!(
                " (first preview {:.1} ms)",
                first.as_secs_f64() * 1e3
            ));
        }
        if let Some(Err(e)) = &self.outcome
            && *e != RenderError::Cancelled
        {
            line.push_str(&format!(": {e}"));
        }
        line
    }
}

/// One running (or finished) render.
struct Running {
    cancel: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
    status: Arc<Mutex<Status>>,
}

/// Starts, cancels and reports on the viewer's background render.
///
/// The film is shared with the job through an `Arc` and is read by the UI while the job writes
/// it. A restart at the same size reuses the film, so tiles not yet redrawn keep showing the
/// previous frame instead of going black. Each job leaves its prepared scene behind, so that
/// the next one, after a camera move, refits its BVH instead of building it again.
pub struct JobControl {
    options: RenderOptions,
    film: Option<Arc<Film>>,
    prepared: Arc<Mutex<Option<PreparedScene>>>,
    running: Option<Running>,
    /// Film publications so far, over all jobs; the UI re-uploads the preview when it changes.
    updates: Arc<AtomicU64>,
    notify: Notify,
}

impl JobControl {
    /// No job yet. `options.progress_every` is replaced by each job's rays per update.
    pub fn new(options: RenderOptions, notify: Notify) -> Self {
        JobControl {
            options,
            film: None,
            prepared: Arc::new(Mutex::new(None)),
            running: None,
            updates: Arc::new(AtomicU64::new(0)),
            notify,
        }
    }

    /// Replaces the function called after each film publication.
    pub fn set_notify(&mut self, notify: Notify) {
        self.notify = notify;
    }

    /// Cancels the job in flight (if any) and waits for its thread, which notices within a few
    /// hundred rays per worker.
    pub fn cancel(&mut self) {
        if let Some(running) = &mut self.running {
            running.cancel.store(true, Ordering::Relaxed);
            if let Some(handle) = running.handle.take() {
                // A panic in the render thread is a bug in the renderer; the status then
                // simply never completes, and the next change starts a fresh job.
                let _ = handle.join();
            }
        }
    }

    /// Cancels the job in flight and starts rendering `scene`, publishing the film every
    /// `rays_per_update` rays per worker.
    pub fn start(&mut self, scene: Scene, rays_per_update: u64) {
        self.cancel();
        let s = &scene.settings;
        let film = match &self.film {
            Some(f)
                if f.width() == s.width
                    && f.height() == s.height
                    && f.samples() == s.samples.max(1) =>
            {
                Arc::clone(f)
            }
            _ => Arc::new(Film::for_scene(&scene)),
        };
        self.film = Some(Arc::clone(&film));
        let cancel = Arc::new(AtomicBool::new(false));
        let status = Arc::new(Mutex::new(Status {
            pixels_total: u64::from(s.width) * u64::from(s.height),
            ..Status::default()
        }));
        let options = RenderOptions {
            progress_every: rays_per_update.max(1),
            ..self.options.clone()
        };
        let thread_cancel = Arc::clone(&cancel);
        let thread_status = Arc::clone(&status);
        let updates = Arc::clone(&self.updates);
        let notify = Arc::clone(&self.notify);
        let cache = Arc::clone(&self.prepared);
        let handle = std::thread::Builder::new()
            .name("rayq-view-render".into())
            .spawn(move || {
                let start = Instant::now();
                let progress = |p: &Progress| {
                    {
                        let mut st = thread_status.lock().unwrap_or_else(PoisonError::into_inner);
                        st.rays_done = p.rays_done;
                        st.pixels_done = p.pixels_done;
                        let elapsed = start.elapsed();
                        st.elapsed = elapsed;
                        st.first_update.get_or_insert(elapsed);
                    }
                    updates.fetch_add(1, Ordering::Relaxed);
                    notify();
                };
                // Only one job runs at a time (`start` joins the last), so the cache is ours.
                let previous = cache.lock().unwrap_or_else(PoisonError::into_inner).take();
                let result = render::prepare_reusing(&scene, previous.as_ref())
                    .map_err(RenderError::OutOfMemory)
                    .and_then(|prepared| {
                        drop(previous);
                        let result = render::render_prepared(
                            &prepared,
                            &options,
                            &film,
                            &thread_cancel,
                            &progress,
                        );
                        *cache.lock().unwrap_or_else(PoisonError::into_inner) = Some(prepared);
                        result
                    });
                {
                    let mut st = thread_status.lock().unwrap_or_else(PoisonError::into_inner);
                    st.elapsed = start.elapsed();
                    st.outcome = Some(result);
                }
                updates.fetch_add(1, Ordering::Relaxed);
                notify();
            });
        let handle = match handle {
            Ok(h) => Some(h),
            Err(e) => {
                let mut st = status.lock().unwrap_or_else(PoisonError::into_inner);
                st.outcome = Some(Err(RenderError::ThreadPool(e.to_string())));
                None
            }
        };
        self.running = Some(Running {
            cancel,
            handle,
            status,
        });
    }

    /// The film the latest job renders into.
    pub fn film(&self) -> Option<&Arc<Film>> {
        self.film.as_ref()
    }

    /// Film publications so far, over all jobs.
    pub fn updates(&self) -> u64 {
        self.updates.load(Ordering::Relaxed)
    }

    /// A copy of the latest job's status.
    pub fn status(&self) -> Option<Status> {
        self.running.as_ref().map(|r| {
            r.status
                .lock()
                .unwrap_or_else(PoisonError::into_inner)
                .clone()
        })
    }

    /// Whether the latest job has returned (or there is none).
    pub fn is_idle(&self) -> bool {
        self.status().is_none_or(|s| s.is_done())
    }

    /// Blocks until the latest job returns or `timeout` passes; returns whether it returned.
    pub fn wait(&self, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        while !self.is_idle() {
            if Instant::now() >= deadline {
                return false;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        true
    }
}

impl Drop for JobControl {
    fn drop(&mut self) {
        self.cancel();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(width: u32, height: u32) -> Scene {
        let text = format!(
            "render {{ width: {width}, height: {height}, max_depth: 8 }}
             camera {{ eye: (0, 2, -8), look_at: (0, 1, 0) }}
             light point {{ position: (5, 8, -5) }}
             material mirror {{ reflectivity: 0.9 }}
             plane {{ normal: (0, 1, 0), offset: 0 }}
             sphere {{ center: (-1, 1, 0), radius: 1, material: mirror }}
             sphere {{ center: (1.2, 1, 0.5), radius: 1, material: mirror }}"
        );
        let (_, compiled) = crate::compile_str("job.scene", &text);
        compiled.scene.expect("the test scene compiles")
    }

    fn control() -> JobControl {
        JobControl::new(RenderOptions::default(), Arc::new(|| {}))
    }

    #[test]
    fn a_job_finishes_and_fills_the_film() {
        let mut jobs = control();
        jobs.start(scene(64, 48), 1000);
        assert!(jobs.wait(Duration::from_secs(30)));
        let status = jobs.status().unwrap();
        assert!(status.is_complete(), "{status:?}");
        assert_eq!(status.pixels_done, 64 * 48);
        assert!(status.first_update.is_some());
        assert!(jobs.updates() >= 2);
        assert!(jobs.film().unwrap().to_rgb8().iter().any(|&b| b > 0));
    }

    #[test]
    fn cancellation_stops_a_job_promptly() {
        // Large enough to take seconds; cancelled right after it starts.
        let mut jobs = control();
        jobs.start(scene(4000, 3000), 1 << 14);
        std::thread::sleep(Duration::from_millis(20));
        let start = Instant::now();
        jobs.cancel();
        let took = start.elapsed();
        let status = jobs.status().unwrap();
        assert_eq!(status.outcome, Some(Err(RenderError::Cancelled)));
        // Not a timing assertion on speed: a generous bound that only a job that ignored the
        // flag (and rendered 12 Mpixel at depth 8) would exceed.
        assert!(took < Duration::from_secs(5), "cancel took {took:?}");
        assert!(status.pixels_done < status.pixels_total);
    }

    #[test]
    fn a_restart_at_the_same_size_reuses_the_film() {
        let mut jobs = control();
        jobs.start(scene(32, 24), 1000);
        let first = Arc::clone(jobs.film().unwrap());
        jobs.start(scene(32, 24), 1000);
        assert!(Arc::ptr_eq(&first, jobs.film().unwrap()));
        jobs.start(scene(16, 12), 1000);
        assert_eq!(jobs.film().unwrap().width(), 16);
        assert!(jobs.wait(Duration::from_secs(30)));
        assert!(jobs.status().unwrap().is_complete());
    }
}
