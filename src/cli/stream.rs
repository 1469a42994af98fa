//! Streaming element-wise commands over inputs larger than memory.
//!
//! The job is cut into chunks of [`chunk_elements`] elements. A reader
//! thread reads the next chunk of every operand (positioned reads of the
//! open `.npy` files; broadcast operands are read once and reused) while
//! the main thread converts and computes the current one and a writer
//! thread appends the previous result to the temporary output files (the
//! header first: the output shape is known up front). The input, output
//! and status buffers circulate between the three (see [`Spare`]), so they
//! are allocated once. Peak memory is a few chunks, whatever the file size.
//!
//! The strict policy holds: the first chunk with an invalid element stops
//! the job and the temporary files are removed, so nothing partial is ever
//! left. The output is renamed over the target only after the last chunk;
//! with `-o -` it is spilled to a temporary file and copied to stdout only
//! after every chunk passed the check (so no byte is written before the
//! strict check has finished, and memory stays bounded).

use std::fs::File;
use std::io::{BufWriter, IsTerminal, Write};
use std::sync::mpsc::{sync_channel, SyncSender, TrySendError};
use std::time::{Duration, Instant};

use super::interrupt::Temporary;
use super::io::{self, write_failure, Common, Kind, Operand, Output};
use super::Failure;
use orient::npy::{self, Element};
use orient::status;
use orient::{Engine, Real};

/// Elements per chunk: 256 Ki (2^18), or `ORIENT_STREAM_CHUNK` (at least
/// 1; the tests lower it to cross chunk boundaries with small files).
/// Measured on 10 M f32 points rotated by one quaternion (2 cores): 2^18
/// took 0.20 s against 0.24 s for 2^20, whose in-flight buffers are four
/// times larger to fault in; a GPU submit per chunk costs ~0.1 ms.
pub fn chunk_elements() -> usize {
    std::env::var("ORIENT_STREAM_CHUNK")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
        .unwrap_or(1 << 18)
        .max(1)
}

/// Bytes of an output from which a [`Flusher`] runs (smaller outputs are
/// synced once, at the end, without a thread).
const FLUSH_FROM: u64 = 8 << 20;

/// Syncs an output's data to disk while the job is still writing it.
///
/// An output is synced before it is renamed over its target, so that a
/// crash cannot leave a partial file where the user's earlier one was.
/// Synced only then, the disk writes the whole file back after the job
/// (10 M f32 points, 120 MB, 2 cores: 0.14-0.17 s of a 0.32 s run). This
/// thread syncs what the writer has handed the kernel so far each time the
/// writer says another chunk is written, so the disk writes back while
/// later chunks are computed and the final sync is left the tail: that
/// run takes 0.27 s in medians (11 interleaved runs each).
///
/// A sync's error ends the thread and is returned by [`Flusher::finish`]:
/// the kernel reports a writeback error once per open file, and this
/// thread's descriptor is a duplicate of the writer's, so an error it saw
/// would be missing from the final sync. A flusher dropped without
/// `finish` (the job failed) lets its thread end after its current sync,
/// unjoined, so an error exit does not wait for the disk.
struct Flusher {
    kick: Option<SyncSender<()>>,
    thread: Option<std::thread::JoinHandle<std::io::Result<()>>>,
}

impl Flusher {
    /// Starts the thread on a duplicate of `file`.
    fn start(file: &File) -> std::io::Result<Flusher> {
        let f = file.try_clone()?;
        // One pending kick at most: kicks while a sync runs are merged.
        let (kick, rx) = sync_channel::<()>(1);
        let thread = std::thread::Builder::new()
            .name("orient-flush".into())
            .spawn(move || {
                for () in rx {
                    f.sync_data()?;
                }
                Ok(())
            })?;
        Ok(Flusher {
            kick: Some(kick),
            thread: Some(thread),
        })
    }

    /// Asks for another sync without waiting for it; false when the
    /// thread has ended (on an error, which `finish` returns).
    fn kick(&self) -> bool {
        match &self.kick {
            Some(k) => !matches!(k.try_send(()), Err(TrySendError::Disconnected(_))),
            None => false,
        }
    }

    /// Stops the thread after at most one more sync (a kick still
    /// pending); its error, if any.
    fn finish(mut self) -> std::io::Result<()> {
        self.kick = None;
        match self.thread.take().map(|t| t.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(std::io::Error::other("the flush thread failed")),
            None => Ok(()),
        }
    }
}

/// The background syncing of one output file while it is written: a
/// [`Flusher`] from [`FLUSH_FROM`] bytes on, for outputs that are synced
/// at all (a file target, not `--no-sync`). Where the thread cannot be
/// started (no descriptor or thread to spare), the final sync does all
/// the work, as for a small output.
pub(super) struct Background {
    on: bool,
    written: u64,
    flusher: Option<Flusher>,
    tried: bool,
}

impl Background {
    /// Background syncing for an output that is synced (`on`), else none.
    pub(super) fn new(on: bool) -> Background {
        Background {
            on,
            written: 0,
            flusher: None,
            tried: false,
        }
    }

    /// Notes `bytes` more handed to `file`: starts the flusher once the
    /// output reaches [`FLUSH_FROM`], else asks it for another sync; the
    /// error of a flusher that has stopped on one.
    pub(super) fn wrote(&mut self, file: &File, bytes: u64) -> std::io::Result<()> {
        self.written += bytes;
        if let Some(f) = &self.flusher {
            if !f.kick() {
                let stopped = self.flusher.take().map(Flusher::finish);
                return Err(stopped
                    .and_then(|r| r.err())
                    .unwrap_or_else(|| std::io::Error::other("the flush thread stopped")));
            }
        } else if self.on && !self.tried && self.written >= FLUSH_FROM {
            self.tried = true;
            if let Ok(f) = Flusher::start(file) {
                f.kick();
                self.flusher = Some(f);
            }
        }
        Ok(())
    }

    /// Stops the flusher after its last sync; its error, if any.
    pub(super) fn finish(&mut self) -> std::io::Result<()> {
        match self.flusher.take() {
            Some(f) => f.finish(),
            None => Ok(()),
        }
    }
}

/// An output being written a chunk at a time into a temporary file; the
/// file is removed unless [`Sink::commit`] renames it over the target (or
/// copies it to stdout, or through a non-regular file).
pub struct Sink {
    tmp: Temporary,
    out: Output,
    writer: Option<BufWriter<File>>,
    /// The finished file, after [`Sink::prepare`].
    ready: Option<File>,
    name: String,
    /// The file's syncing while it is written (files only: the spill file
    /// for stdout is never synced).
    background: Background,
}

impl Sink {
    /// Creates the temporary file for `out` and writes the header.
    pub fn create(out: &Output, shape: &[usize], dtype: npy::Dtype) -> Result<Sink, Failure> {
        let (tmp, f) = out.create_temporary()?;
        let mut sink = Sink {
            tmp,
            out: out.clone(),
            writer: None,
            ready: None,
            name: out.path().to_string(),
            background: Background::new(out.sync()),
        };
        let mut w = BufWriter::with_capacity(1 << 20, f);
        w.write_all(&npy::header(shape, dtype))
            .map_err(|e| write_failure(&sink.name, e))?;
        sink.writer = Some(w);
        Ok(sink)
    }

    /// Appends values, and once the output is large has the data so far
    /// synced in the background ([`Flusher`]; its error fails the next
    /// write).
    pub fn write<T: Element>(&mut self, data: &[T]) -> Result<(), Failure> {
        let name = &self.name;
        let Some(w) = self.writer.as_mut() else {
            return Err(write_failure(
                name,
                std::io::Error::other("output already closed"),
            ));
        };
        npy::write_values(w, data).map_err(|e| write_failure(name, e))?;
        let bytes = std::mem::size_of_val(data) as u64;
        self.background
            .wrote(w.get_ref(), bytes)
            .map_err(|e| write_failure(name, e))?;
        Ok(())
    }

    /// Flushes the file and, when it has a target and not `--no-sync`,
    /// syncs it (after the flusher's last sync and its error): every
    /// output of a job is prepared before any is renamed, so a failure
    /// leaves all the targets as they were.
    pub fn prepare(&mut self) -> Result<(), Failure> {
        if self.ready.is_some() {
            return Ok(());
        }
        let w = self.writer.take().ok_or_else(|| {
            write_failure(&self.name, std::io::Error::other("output already closed"))
        })?;
        let result = (|| {
            let f = w.into_inner().map_err(|e| e.into_error())?;
            self.background.finish()?;
            if self.out.sync() {
                f.sync_all()?;
            }
            Ok(f)
        })();
        self.ready = Some(result.map_err(|e| write_failure(&self.name, e))?);
        Ok(())
    }

    /// Prepares the file (if not yet) and renames it over the target,
    /// then syncs the target's folder unless `--no-sync` (or copies it to
    /// stdout, or through a non-regular file, and removes it).
    pub fn commit(mut self) -> Result<(), Failure> {
        self.prepare()?;
        let mut f = self.ready.take().expect("prepared above");
        self.out.finish(&self.tmp, &mut f)
    }
}

/// A progress line on stderr (only on a terminal, and not with `--quiet`).
struct Progress {
    on: bool,
    n: usize,
    bytes_per_elem: usize,
    start: Instant,
    last: Instant,
}

impl Progress {
    fn new(common: &Common, n: usize, bytes_per_elem: usize) -> Progress {
        let now = Instant::now();
        Progress {
            on: !common.quiet && std::io::stderr().is_terminal(),
            n,
            bytes_per_elem,
            start: now,
            last: now,
        }
    }

    fn update(&mut self, done: usize) {
        if !self.on || self.last.elapsed() < Duration::from_millis(200) {
            return;
        }
        self.last = Instant::now();
        let secs = self.start.elapsed().as_secs_f64().max(1e-9);
        let pct = 100.0 * done as f64 / self.n.max(1) as f64;
        let width = 30;
        let filled = (pct / 100.0 * width as f64) as usize;
        eprint!(
            "\rorient: [{}{}] {pct:5.1}% {done}/{} elements, {:.1} M/s, {:.0} MB/s ",
            "#".repeat(filled.min(width)),
            "-".repeat(width - filled.min(width)),
            self.n,
            done as f64 / secs / 1e6,
            (done * self.bytes_per_elem) as f64 / secs / 1e6,
        );
    }

    fn clear(&self) {
        if self.on && self.start.elapsed() >= Duration::from_millis(200) {
            eprint!("\r\x1b[K");
        }
    }
}

/// Counts of each status bit and the first invalid element.
#[derive(Default)]
struct Tally {
    counts: [u64; 10],
    invalid: u64,
    first: Option<(usize, u32, String)>,
    /// Whether the job computes in f64 (for naming the culprits).
    f64: bool,
}

impl Tally {
    fn add(&mut self, bits: &[u32], start: usize, ops: &[Operand]) {
        // Valid data is almost all zeros: blocks whose OR is 0 are skipped
        // (a reduction the compiler vectorizes; the word-by-word loop
        // cost 7 % of a 10 M-point rotate).
        const BLOCK: usize = 256;
        for (blk, words) in bits.chunks(BLOCK).enumerate() {
            if words.iter().fold(0, |a, &b| a | b) != 0 {
                self.add_block(words, start, blk * BLOCK, ops);
            }
        }
    }

    /// Words `local..` of the chunk that starts at element `start`.
    fn add_block(&mut self, bits: &[u32], start: usize, local: usize, ops: &[Operand]) {
        for (j, &b) in bits.iter().enumerate() {
            let i = local + j;
            if b == 0 {
                continue;
            }
            for (k, c) in self.counts.iter_mut().enumerate() {
                *c += u64::from(b >> k & 1);
            }
            if b & status::INVALID != 0 {
                self.invalid += 1;
                if self.first.is_none() {
                    let bits = b & status::INVALID;
                    let whose = io::culprits(ops, i, bits, self.f64);
                    self.first = Some((start + i, bits, whose));
                }
            }
        }
    }

    /// The strict failure after `done` of `n` elements.
    fn failure(&self, done: usize, n: usize) -> Option<Failure> {
        let (first, bits, whose) = self.first.as_ref()?;
        let scope = if done < n {
            format!(" in the first {done} of {n} (stopped there)")
        } else {
            String::new()
        };
        Some(Failure::invalid(format!(
            "{} invalid element(s){scope}; first at index {first}{whose}: {} (pass --lenient to write NaN there instead)",
            self.invalid,
            status::describe(*bits)
        )))
    }

    /// The lenient warning and the summary of the other bits.
    fn report(&self, common: &Common) {
        if common.quiet {
            return;
        }
        if let Some((first, bits, whose)) = &self.first {
            eprintln!(
                "orient: warning: {} invalid element(s) written as NaN; first at index {first}{whose}: {}",
                self.invalid,
                status::describe(*bits)
            );
        }
        let parts: Vec<String> = (0..10)
            .filter(|&k| (1u32 << k) & status::INVALID == 0 && self.counts[k] > 0)
            .map(|k| format!("{} {}", self.counts[k], status::describe(1 << k)))
            .collect();
        if !parts.is_empty() {
            eprintln!("orient: note: {}", parts.join("; "));
        }
    }
}

/// Buffers of an earlier chunk, handed back once written, for the next
/// chunk's job to reuse: fresh pages cost a page fault each, and for the
/// memory-bound kernels those faults cost as much as the kernel.
#[derive(Default)]
pub struct Spare<R> {
    /// An output buffer (any length; resize it).
    pub out: Vec<R>,
    /// A status buffer (any length).
    pub status: Vec<u32>,
    /// The engine's status words of an earlier call (`Engine::run_reusing`).
    pub engine: orient::Status,
}

impl<R> Spare<R> {
    /// The status buffer, as `n` zero words (a chunk's starting status).
    pub fn zeroed_status(&mut self, n: usize) -> Vec<u32> {
        let mut status = std::mem::take(&mut self.status);
        status.clear();
        status.resize(n, 0);
        status
    }
}

/// An element-wise job: `n` output elements (of `out_kind`) from `ops`
/// (each `n` or 1 long), without a leading axis when `bare`.
pub struct Plan<'a> {
    pub engine: &'a Engine,
    pub common: &'a Common,
    pub ops: &'a [&'a Operand],
    pub n: usize,
    pub bare: bool,
    pub out_kind: Kind,
    pub dest: &'a Output,
    pub status_dest: &'a Option<Output>,
}

/// Runs `job` on each chunk (the chunk's operands and length, and the
/// [`Spare`] buffers it may reuse; it returns the chunk's output and
/// status words) and writes the results, applying the strict/lenient
/// policy as in [`io::check_status`]. Input, output and status buffers
/// circulate between the reader, the job and the writer, so a long file
/// allocates them once.
pub fn run<R, F>(plan: &Plan<'_>, mut job: F) -> Result<(), Failure>
where
    R: Real + Element + Send,
    F: FnMut(&[Operand], usize, &mut Spare<R>) -> Result<(Vec<R>, Vec<u32>), Failure>,
{
    let Plan {
        engine: _,
        common,
        ops,
        n,
        bare,
        out_kind,
        dest,
        status_dest,
    } = *plan;
    let chunk = chunk_elements();
    let chunks = n.div_ceil(chunk);
    let elem = out_kind.elem_shape();
    let mut sink = Sink::create(dest, &io::out_shape(n, bare, elem), R::DTYPE)?;
    let mut status_sink = match status_dest {
        Some(s) => Some(Sink::create(
            s,
            &io::out_shape(n, bare, &[]),
            npy::Dtype::U32,
        )?),
        None => None,
    };
    let in_bytes: usize = ops
        .iter()
        .filter(|o| o.len > 1)
        .map(|o| o.kind.width() * o.data.dtype().size())
        .sum();
    let mut progress = Progress::new(
        common,
        n,
        in_bytes + elem.iter().product::<usize>() * std::mem::size_of::<R>(),
    );
    let mut tally = Tally {
        f64: R::IS_F64,
        ..Tally::default()
    };
    let result = std::thread::scope(|s| -> Result<(), Failure> {
        // Reader: the next chunk of every operand, one chunk ahead.
        let (tx_in, rx_in) = sync_channel::<Result<Vec<Operand>, Failure>>(1);
        // Chunks the job is done with, back to the reader.
        let (tx_used, rx_used) = sync_channel::<Vec<Operand>>(2);
        s.spawn(move || {
            for k in 0..chunks {
                let start = k * chunk;
                let m = chunk.min(n - start);
                let mut used = rx_used.try_recv().ok().map(|v| v.into_iter());
                let read: Result<Vec<Operand>, Failure> = ops
                    .iter()
                    .map(|o| {
                        let reuse = used.as_mut().and_then(|u| u.next());
                        o.chunk(start, m, common, reuse)
                    })
                    .collect();
                let failed = read.is_err();
                if tx_in.send(read).is_err() || failed {
                    break;
                }
            }
        });
        // Writer: the previous chunk's results.
        let (tx_out, rx_out) = sync_channel::<(Vec<R>, Vec<u32>)>(1);
        // Written buffers, back to the job.
        let (tx_written, rx_written) = sync_channel::<(Vec<R>, Vec<u32>)>(2);
        let sinks = (&mut sink, &mut status_sink);
        let writer = s.spawn(move || -> Result<(), Failure> {
            let (sink, status_sink) = sinks;
            for (out, st) in rx_out {
                sink.write(&out)?;
                if let Some(ss) = status_sink.as_mut() {
                    ss.write(&st)?;
                }
                let _ = tx_written.try_send((out, st));
            }
            Ok(())
        });
        let mut spare = Spare::<R>::default();
        let mut computed = Ok(());
        for k in 0..chunks {
            let start = k * chunk;
            let m = chunk.min(n - start);
            let step = (|| {
                let chunk_ops = rx_in
                    .recv()
                    .map_err(|_| Failure::runtime("the reader thread stopped"))??;
                if let Ok((out, st)) = rx_written.try_recv() {
                    (spare.out, spare.status) = (out, st);
                }
                let (mut out, st) = job(&chunk_ops, m, &mut spare)?;
                tally.add(&st, start, &chunk_ops);
                let _ = tx_used.try_send(chunk_ops);
                if !common.lenient {
                    if let Some(f) = tally.failure(start + m, n) {
                        return Err(f);
                    }
                }
                if out_kind == Kind::Quat && common.scalar_first {
                    io::to_scalar_first(&mut out);
                }
                Ok((out, st))
            })();
            match step {
                Ok(pair) => {
                    if tx_out.send(pair).is_err() {
                        break; // the writer failed: its error is below
                    }
                }
                Err(f) => {
                    computed = Err(f);
                    break;
                }
            }
            progress.update(start + m);
        }
        drop(tx_out);
        drop(rx_in);
        let written = writer
            .join()
            .unwrap_or_else(|_| Err(Failure::runtime("the writer thread failed")));
        computed.and(written)
    });
    progress.clear();
    result?;
    tally.report(common);
    commit_all(sink, status_sink)
}

/// Renames a job's output and status file into place, both prepared
/// (whole, synced) before either is renamed, so a failure leaves both
/// targets as they were. An output copied to stdout or through a
/// non-regular file goes first: that copy can fail midway (a closed
/// pipe), a rename of a prepared file hardly.
fn commit_all(mut sink: Sink, mut status_sink: Option<Sink>) -> Result<(), Failure> {
    if let Some(s) = status_sink.as_mut() {
        s.prepare()?;
    }
    sink.prepare()?;
    match status_sink {
        Some(s) if sink.out.is_file() => {
            let status_out = s.out.clone();
            s.commit()?;
            sink.commit().inspect_err(|_| status_out.undo_new())
        }
        Some(s) => {
            sink.commit()?;
            s.commit()
        }
        None => sink.commit(),
    }
}

#[cfg(test)]
mod tests {
    use super::{commit_all, Flusher, Output, Sink, FLUSH_FROM};
    use crate::cli::io::tests::{read_f32, scratch_folder};
    use orient::npy;

    /// A large output gets its background flusher once it passes
    /// FLUSH_FROM (not before; never with `--no-sync`), and the committed
    /// file holds every value in order, with no temporary left beside it.
    #[test]
    fn large_output_is_flushed_while_written() {
        for sync in [true, false] {
            let dir = scratch_folder(&format!("flush-{sync}"));
            let path = dir.join("out.npy");
            let out = Output::check(path.to_str().unwrap(), &[], true)
                .unwrap()
                .synced(sync);
            let chunk = (3usize << 20) / 4; // 3 MiB of f32
            let chunks = 4;
            let mut sink = Sink::create(&out, &[chunks * chunk], npy::Dtype::F32).unwrap();
            let mut expected = Vec::new();
            for k in 0..chunks {
                let data: Vec<f32> = (0..chunk).map(|i| (k * chunk + i) as f32).collect();
                sink.write(&data).unwrap();
                expected.extend_from_slice(&data);
                let passed = sync && ((k + 1) * chunk * 4) as u64 >= FLUSH_FROM;
                assert_eq!(
                    sink.background.flusher.is_some(),
                    passed,
                    "sync {sync}, after chunk {k}"
                );
            }
            sink.commit().unwrap();
            let (shape, values) = read_f32(&path);
            assert_eq!(shape, [chunks * chunk]);
            assert!(
                values == expected,
                "sync {sync}: the file differs from what was written"
            );
            let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
            assert_eq!(
                left.len(),
                1,
                "sync {sync}: a temporary was left beside the output"
            );
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }

    /// A sink in a fresh folder of its own, for the tests below.
    fn sink_in(tag: &str, values: usize) -> (std::path::PathBuf, Sink) {
        let dir = scratch_folder(tag);
        let path = dir.join("out.npy");
        let out = Output::check(path.to_str().unwrap(), &[], true).unwrap();
        (dir, Sink::create(&out, &[values], npy::Dtype::F32).unwrap())
    }

    /// /dev/null opened for writing: it cannot be synced (EINVAL), so a
    /// flusher on it fails at its first sync.
    #[cfg(target_os = "linux")]
    fn unsyncable() -> std::fs::File {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/null")
            .unwrap()
    }

    /// Gives `sink` a flusher whose syncs fail (on [`unsyncable`]),
    /// already kicked.
    #[cfg(target_os = "linux")]
    fn fail_its_syncs(sink: &mut Sink) {
        let flusher = Flusher::start(&unsyncable()).unwrap();
        flusher.kick();
        sink.background.flusher = Some(flusher);
        sink.background.tried = true;
    }

    /// A sync that fails in the flusher (here: /dev/null, which cannot be
    /// synced) is returned by `finish`, so the commit fails instead of
    /// losing the error.
    #[cfg(target_os = "linux")]
    #[test]
    fn flusher_keeps_its_sync_error() {
        let f = unsyncable();
        let flusher = Flusher::start(&f).unwrap();
        flusher.kick();
        assert!(flusher.finish().is_err());
        // And a flusher that was never kicked finishes cleanly.
        assert!(Flusher::start(&f).unwrap().finish().is_ok());
    }

    /// The flusher's error fails the commit: the target is not created
    /// and no temporary is left.
    #[cfg(target_os = "linux")]
    #[test]
    fn a_failed_background_sync_fails_the_commit() {
        let (dir, mut sink) = sink_in("flush-commit", 4);
        sink.write(&[1.0f32, 2.0, 3.0, 4.0]).unwrap();
        fail_its_syncs(&mut sink);
        let e = sink
            .commit()
            .expect_err("the flusher's error must fail the commit");
        assert!(e.message.contains("cannot write"), "{}", e.message);
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            0,
            "something was left"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A status file and an output whose background sync failed: neither
    /// target is replaced (the status file is prepared, not renamed,
    /// before the output fails).
    #[cfg(target_os = "linux")]
    #[test]
    fn a_failed_output_leaves_its_status_target_alone() {
        let (dir, mut sink) = sink_in("flush-pair", 4);
        sink.write(&[1.0f32, 2.0, 3.0, 4.0]).unwrap();
        fail_its_syncs(&mut sink);
        let st_path = dir.join("st.npy");
        std::fs::write(&st_path, b"precious").unwrap();
        let st_out = Output::check(st_path.to_str().unwrap(), &[], true).unwrap();
        let mut st_sink = Sink::create(&st_out, &[4], npy::Dtype::U32).unwrap();
        st_sink.write(&[0u32; 4]).unwrap();
        assert!(commit_all(sink, Some(st_sink)).is_err());
        assert_eq!(std::fs::read(&st_path).unwrap(), b"precious");
        assert!(!dir.join("out.npy").exists());
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "a temporary was left"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A new status file and a new output whose name a file took while the
    /// job ran: the job fails (exit 2) and the status file it had put in
    /// place is removed again, so neither target is left changed.
    #[test]
    fn a_status_file_goes_when_its_output_cannot_be_placed() {
        let dir = crate::cli::io::tests::scratch_folder("stream-undo");
        let (o, s) = (dir.join("o.npy"), dir.join("s.npy"));
        let out = Output::check(o.to_str().unwrap(), &[], false).unwrap();
        let st = Output::check(s.to_str().unwrap(), &[], false).unwrap();
        let mut sink = Sink::create(&out, &[2], npy::Dtype::F32).unwrap();
        sink.write(&[1.0f32, 2.0]).unwrap();
        let mut st_sink = Sink::create(&st, &[2], npy::Dtype::U32).unwrap();
        st_sink.write(&[0u32; 2]).unwrap();
        std::fs::write(&o, b"appeared").unwrap();
        let e = commit_all(sink, Some(st_sink)).expect_err("the name is taken");
        assert_eq!(e.code, 2, "{}", e.message);
        assert_eq!(std::fs::read(&o).unwrap(), b"appeared");
        assert!(!s.exists());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Once the flusher has stopped on an error, the next write fails
    /// with it, instead of the job running on to the commit.
    #[cfg(target_os = "linux")]
    #[test]
    fn a_failed_background_sync_fails_the_next_write() {
        let (dir, mut sink) = sink_in("flush-write", 1 << 20);
        fail_its_syncs(&mut sink);
        let start = std::time::Instant::now();
        let failed = loop {
            if let Err(e) = sink.write(&[0.0f32]) {
                break e;
            }
            assert!(start.elapsed().as_secs() < 10, "the writes never failed");
            std::thread::sleep(std::time::Duration::from_millis(1));
        };
        assert!(
            failed.message.contains("cannot write"),
            "{}",
            failed.message
        );
        drop(sink);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
