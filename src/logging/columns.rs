//! Per-frame rows held back and sent as columns: every scalar, transform and drawn row of a run
//! goes into [`Columns`] at its (frame, sim_time), and leaves as one `send_columns` call per
//! entity per batch instead of one `log` call per row. Every series goes out after
//! [`BATCH_FRAMES`] frames, every [`LIVE_LAG_S`] of wall time when a viewer is attached, and at
//! finish (which the run reaches on Ctrl-C and on failure too); when the rows held reach
//! [`BATCH_BYTES`], the heavy series (drawn rows: surfaces, particles) go out first, so light
//! ones (scalars, transforms) make few, long chunks; without a viewer, a held series at rest
//! waits on through the batches until it changes or the run ends. Every row keeps its own frame
//! and time.
//! A series put at every frame ([`held`]) sends a stretch of equal values as its first and last
//! frames, which the viewer draws and reads (latest-at) as it would every frame, and which
//! [`super::readback`] fills back in: what is read back is what was put, frame for frame. What
//! the SDK holds beyond is bounded by [`IN_FLIGHT`].

use std::sync::Arc;
use std::time::Instant;

use rerun::external::arrow::array::{Array, ArrayRef, ListArray};
use rerun::external::arrow::buffer::{NullBuffer, OffsetBuffer};
use rerun::external::arrow::datatypes::Field;
use rerun::{EntityPath, RecordingStream, SerializedComponentBatch, SerializedComponentColumn};

use super::{LogError, rr};

/// Bytes of rows held before a batch is sent (the rows' own arrays, about what the batch costs).
/// A batch sent early costs a chunk per series, and the file's footer keeps an index entry for
/// each chunk until the end (about 3 kB, twice that while it is written): at 1 000 cups, 32 MiB
/// split every series of a 192-frame run in two, 7 000 more chunks, 10% more bytes and no lower
/// peak; 64 MiB holds that run's 192 frames in one batch at the same peak.
pub const BATCH_BYTES: usize = 64 << 20;
/// Frames held before a batch is sent (unless [`BATCH_BYTES`] come first). Each batch costs a
/// chunk per series, and a chunk about 0.2 ms of the writer's: the paper scene stepped 20 000
/// frames wrote 3.1 MB in batches of 256 frames, 2.4 MB in batches of 1 024 and 2.3 MB in
/// batches of 4 096 (600 chunks of its 30 series against 150).
pub const BATCH_FRAMES: u64 = 4096;
/// With a viewer attached, a batch goes out at least this often (s of wall time).
pub const LIVE_LAG_S: f64 = 0.1;
/// A series holding this many bytes is heavy: it goes out first when [`BATCH_BYTES`] is reached.
pub const HEAVY_BYTES: usize = 64 << 10;
/// A series holding this many bytes goes out at the next frame on its own, whatever the batch:
/// a heavy drawn series (the paper scene's bowl: a liquid solid of 8 190 triangles is 210 kB)
/// is compressed and written while the run goes on, not after its last frame, and a chunk's own
/// cost (about 3 kB and 0.2 ms of the writer's) is small beside it.
pub const SEND_BYTES: usize = 256 << 10;
/// A batch of this many bytes hands its memory back to the system once sent ([`trim`], which
/// walks the heap: a small scene's batches are not worth it).
pub const TRIM_BYTES: usize = 8 << 20;
/// Bytes the SDK may hold between its batcher and the sink before the logging thread waits (its
/// own default is 100 MiB).
pub const IN_FLIGHT: u64 = 32 << 20;

/// The SDK's batcher settings for a recording: its defaults (or its low-latency ones with a
/// viewer attached), with [`IN_FLIGHT`] bytes in flight.
pub fn batcher(live: bool) -> rerun::log::ChunkBatcherConfig {
    use rerun::log::ChunkBatcherConfig;
    let base = if live { ChunkBatcherConfig::LOW_LATENCY } else { ChunkBatcherConfig::DEFAULT };
    ChunkBatcherConfig { max_bytes_in_flight: IN_FLIGHT, ..base }
}

/// Whether the scalar series at `path` (no leading `/`) is put at every frame of a run, so a
/// stretch of equal values may be sent as its ends: the `plots/` series, but for a compound
/// vessel's bodies (they come and go) and the drawn particle count (put only while sampling).
pub fn held(path: &str) -> bool {
    let path = path.trim_start_matches('/');
    path.starts_with("plots/") && !path.contains("/bodies/") && path != "plots/particles/logged"
}

/// A series of one entity: its rows' times and data.
struct Series {
    path: EntityPath,
    frames: Vec<i64>,
    secs: Vec<f64>,
    data: Data,
    bytes: usize,
    /// [`held`]: an equal value replaces the last row's time when the row before is equal too.
    held: bool,
    /// A held series: the bits of the last value it sent (a stretch at rest waits on, [`Columns::begin`]).
    sent: Option<u64>,
}

enum Data {
    /// One `Scalars` value a row.
    Scalars(Vec<f64>),
    /// One `Transform3D` a row: translation and quaternion (x, y, z, w), and the row's other
    /// components of the same entity ([`Columns::with`], mostly none).
    Transforms(Vec<([f32; 3], [f32; 4])>, Vec<Vec<SerializedComponentBatch>>),
    /// Each row's component batches (an archetype's, serialised), components by descriptor.
    Rows(Vec<Vec<SerializedComponentBatch>>),
}

/// The rows held back, by entity.
pub(super) struct Columns {
    series: Vec<Series>,
    /// By the path's own precomputed hash (a lookup a scalar: SipHash over it was a fifth of
    /// the per-frame calls).
    index: crate::vessel::hull::IndexMap<EntityPath, usize>,
    bytes: usize,
    frames: u64,
    flushed: Instant,
    live: bool,
    /// The current (frame, sim_time s).
    now: (i64, f64),
    /// A series holds [`SEND_BYTES`] or more.
    heavy: bool,
}

/// What a series holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Kind {
    /// `Scalars`.
    Scalars,
    /// `Transform3D` translations and rotations.
    Transforms,
    /// Any archetype's rows.
    Rows,
}

/// A series' handle (stable for the run).
pub(super) type Slot = usize;

impl Columns {
    /// An empty set; `live`: a viewer is attached (batches go out every [`LIVE_LAG_S`]).
    pub fn new(live: bool) -> Columns {
        Columns {
            series: Vec::new(),
            index: Default::default(),
            bytes: 0,
            frames: 0,
            flushed: Instant::now(),
            live,
            now: (0, 0.0),
            heavy: false,
        }
    }

    /// The slot of `path`'s series of `kind` (made on first use).
    pub fn slot(&mut self, path: &EntityPath, kind: Kind) -> Slot {
        if let Some(&k) = self.index.get(path) {
            return k;
        }
        let data = match kind {
            Kind::Scalars => Data::Scalars(Vec::new()),
            Kind::Transforms => Data::Transforms(Vec::new(), Vec::new()),
            Kind::Rows => Data::Rows(Vec::new()),
        };
        let held = kind == Kind::Scalars && held(&path.to_string());
        let series =
            Series { path: path.clone(), frames: Vec::new(), secs: Vec::new(), data, bytes: 0, held, sent: None };
        self.series.push(series);
        self.index.insert(path.clone(), self.series.len() - 1);
        self.series.len() - 1
    }

    /// Rows from now on are at (`frame`, `secs`) (a new frame, or more rows of this one); a
    /// batch that is due goes out first. Without a viewer attached, a held series at rest (every
    /// row it holds equal to the last value it sent) waits on through a batch: a stretch at rest
    /// goes out once, when it ends or at [`Columns::flush`], not as two rows and a chunk every
    /// batch (the paper scene stepped 20 000 frames, at rest after its 336th, sent 20-odd such
    /// chunks a batch).
    pub fn begin(&mut self, rec: &RecordingStream, frame: i64, secs: f64) -> Result<(), LogError> {
        let rests = !self.live;
        if self.frames >= BATCH_FRAMES || (self.live && self.flushed.elapsed().as_secs_f64() >= LIVE_LAG_S) {
            self.batch(rec, rests)?;
        } else if self.bytes >= BATCH_BYTES {
            self.send(rec, HEAVY_BYTES, rests)?;
            if self.bytes >= BATCH_BYTES {
                self.batch(rec, rests)?;
            }
        } else if self.heavy {
            self.send(rec, SEND_BYTES, rests)?;
        }
        self.heavy = false;
        if self.now.0 != frame || self.frames == 0 {
            self.frames += 1;
        }
        self.now = (frame, secs);
        Ok(())
    }

    /// The entity path of series `slot`.
    pub fn path(&self, slot: Slot) -> &EntityPath {
        &self.series[slot].path
    }

    /// The current (frame, sim_time s).
    pub fn now(&self) -> (i64, f64) {
        self.now
    }

    /// The time of the row just added to series `slot`, and its `bytes`.
    fn stamp(&mut self, slot: Slot, bytes: usize) {
        let s = &mut self.series[slot];
        s.frames.push(self.now.0);
        s.secs.push(self.now.1);
        s.bytes += bytes;
        self.bytes += bytes;
        self.heavy |= s.bytes >= SEND_BYTES;
    }

    /// One scalar at the current frame (into a series of [`Kind::Scalars`]). In a [`held`]
    /// series, a value equal (bit for bit) to the last two held moves the last one to now: a
    /// stretch keeps its first and last frames.
    pub fn scalar(&mut self, slot: Slot, value: f64) {
        let now = self.now;
        let s = &mut self.series[slot];
        let Data::Scalars(v) = &mut s.data else { return };
        let n = v.len();
        if s.held && n >= 2 && [v[n - 2], v[n - 1]].iter().all(|x| x.to_bits() == value.to_bits()) {
            (s.frames[n - 1], s.secs[n - 1]) = now;
            return;
        }
        v.push(value);
        self.stamp(slot, 24);
    }

    /// One transform at the current frame: `translation` and quaternion `rotation` (x, y, z, w)
    /// (into a series of [`Kind::Transforms`]).
    pub fn transform(&mut self, slot: Slot, translation: [f32; 3], rotation: [f32; 4]) {
        if let Data::Transforms(v, more) = &mut self.series[slot].data {
            v.push((translation, rotation));
            more.push(Vec::new());
            self.stamp(slot, 44);
        }
    }

    /// More components in the row just put into series `slot` of [`Kind::Transforms`] (another
    /// archetype of the same entity: a chunk fewer than an entity of its own).
    pub fn with(&mut self, slot: Slot, batches: Vec<SerializedComponentBatch>) {
        let bytes = bytes_of(&batches);
        let s = &mut self.series[slot];
        if let Data::Transforms(_, more) = &mut s.data
            && let Some(row) = more.last_mut()
        {
            row.extend(batches);
            s.bytes += bytes;
            self.bytes += bytes;
        }
    }

    /// One row of component batches at the current frame (into a series of [`Kind::Rows`]).
    pub fn row(&mut self, slot: Slot, batches: Vec<SerializedComponentBatch>) {
        let bytes = 16 + bytes_of(&batches);
        if let Data::Rows(rows) = &mut self.series[slot].data {
            rows.push(batches);
            self.stamp(slot, bytes);
        }
    }

    /// Send every row held, one `send_columns` per entity (and hand a large batch's memory back).
    pub fn flush(&mut self, rec: &RecordingStream) -> Result<(), LogError> {
        self.batch(rec, false)
    }

    /// Send a batch: every row held, but with `rests` the held series at rest ([`Columns::begin`]).
    fn batch(&mut self, rec: &RecordingStream, rests: bool) -> Result<(), LogError> {
        let large = self.bytes >= TRIM_BYTES;
        self.send(rec, 0, rests)?;
        self.frames = 0;
        self.flushed = Instant::now();
        if large {
            trim();
        }
        Ok(())
    }

    /// Send every row held and let go of the series' storage (the end of a run: the file's
    /// footer is written next, and the buffers the batches reused would stay allocated through
    /// it: a 1 000-cup run's 36 MB).
    pub fn close(&mut self, rec: &RecordingStream) -> Result<(), LogError> {
        self.flush(rec)?;
        self.series = Vec::new();
        self.index = Default::default();
        trim();
        Ok(())
    }

    /// Send the series holding at least `min_bytes` (at least one row); with `rests`, not the
    /// held series at rest.
    fn send(&mut self, rec: &RecordingStream, min_bytes: usize, rests: bool) -> Result<(), LogError> {
        for s in &mut self.series {
            if s.frames.is_empty() || s.bytes < min_bytes {
                continue;
            }
            if let (true, Some(bits), Data::Scalars(v)) = (rests && s.held, s.sent, &s.data)
                && v.iter().all(|x| x.to_bits() == bits)
            {
                continue;
            }
            let frames = rerun::log::TimeColumn::new_sequence("frame", s.frames.drain(..));
            let secs = rerun::log::TimeColumn::new_duration_secs("sim_time", s.secs.drain(..));
            match &mut s.data {
                Data::Scalars(v) => {
                    s.sent = v.last().map(|x| x.to_bits());
                    let values = rerun::Scalars::new(v.drain(..)).columns_of_unit_batches().map_err(rr)?;
                    rec.send_columns(s.path.clone(), [frames, secs], values).map_err(rr)?;
                }
                Data::Transforms(v, more) => {
                    let mut columns: Vec<SerializedComponentColumn> = rerun::Transform3D::update_fields()
                        .with_many_translation(v.iter().map(|t| t.0))
                        .with_many_quaternion(v.iter().map(|t| rerun::Quaternion::from_xyzw(t.1)))
                        .columns_of_unit_batches()
                        .map_err(rr)?
                        .collect();
                    let more = std::mem::take(more);
                    if more.iter().any(|row| !row.is_empty()) {
                        columns.extend(self::columns(more)?);
                    }
                    rec.send_columns(s.path.clone(), [frames, secs], columns).map_err(rr)?;
                    v.clear();
                }
                Data::Rows(rows) => {
                    let columns = columns(std::mem::take(rows))?;
                    rec.send_columns(s.path.clone(), [frames, secs], columns).map_err(rr)?;
                }
            }
            self.bytes -= s.bytes;
            s.bytes = 0;
        }
        Ok(())
    }
}

/// The bytes of component batches' arrays (what a row held back costs).
fn bytes_of(batches: &[SerializedComponentBatch]) -> usize {
    batches.iter().map(|b| b.array.get_buffer_memory_size()).sum()
}

/// Rows of component batches as one list column per component: a row without a component is
/// null in its column (it leaves the component as it was), one with it holds its batch.
fn columns(rows: Vec<Vec<SerializedComponentBatch>>) -> Result<Vec<SerializedComponentColumn>, LogError> {
    let mut descriptors: Vec<rerun::ComponentDescriptor> = Vec::new();
    for row in &rows {
        for b in row {
            if !descriptors.contains(&b.descriptor) {
                descriptors.push(b.descriptor.clone());
            }
        }
    }
    let mut out = Vec::with_capacity(descriptors.len());
    for d in descriptors {
        let cells: Vec<Option<&ArrayRef>> =
            rows.iter().map(|row| row.iter().find(|b| b.descriptor == d).map(|b| &b.array)).collect();
        let Some(first) = cells.iter().flatten().next() else { continue };
        let datatype = first.data_type().clone();
        let parts: Vec<&dyn Array> = cells.iter().flatten().map(|a| a.as_ref() as &dyn Array).collect();
        let values = rerun::external::arrow::compute::concat(&parts).map_err(rr)?;
        let offsets = OffsetBuffer::from_lengths(cells.iter().map(|c| c.map_or(0, |a| a.len())));
        let nulls = cells.iter().any(|c| c.is_none()).then(|| NullBuffer::from_iter(cells.iter().map(|c| c.is_some())));
        let list =
            ListArray::try_new(Arc::new(Field::new_list_field(datatype, true)), offsets, values, nulls).map_err(rr)?;
        out.push(SerializedComponentColumn::new(list, d));
    }
    Ok(out)
}

/// Give the memory the rows just sent held back to the system (glibc keeps freed blocks in each
/// thread's arena; the batches are large and come every few frames).
fn trim() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: `malloc_trim` only releases free memory at the top of glibc's heaps; it takes no
    // pointers and is safe to call at any time.
    unsafe {
        libc::malloc_trim(0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The (frame, value) rows a series holds.
    fn rows(c: &Columns, slot: Slot) -> Vec<(i64, f64)> {
        let Data::Scalars(v) = &c.series[slot].data else { panic!("a scalar series") };
        c.series[slot].frames.iter().copied().zip(v.iter().copied()).collect()
    }

    fn put(c: &mut Columns, slot: Slot, frame: i64, value: f64) {
        c.now = (frame, frame as f64 / 24.0);
        c.scalar(slot, value);
    }

    #[test]
    fn a_held_series_keeps_each_stretchs_ends_and_another_keeps_every_row() {
        let mut c = Columns::new(false);
        let held = c.slot(&EntityPath::from("plots/vessels/cup/max_volume"), Kind::Scalars);
        let every = c.slot(&EntityPath::from("solver/uphold/cup/iterations"), Kind::Scalars);
        let values = [0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 2.0, 2.0, 2.0, 0.0];
        for (f, v) in values.iter().enumerate() {
            put(&mut c, held, f as i64, *v);
            put(&mut c, every, f as i64, *v);
        }
        assert_eq!(rows(&c, held), [(0, 0.0), (3, 0.0), (4, 1.0), (5, 1.0), (6, 2.0), (8, 2.0), (9, 0.0)]);
        assert_eq!(rows(&c, every).len(), values.len());
        assert!(c.series[held].held && !c.series[every].held);
    }

    /// A drawn series that alone reaches [`SEND_BYTES`] leaves at the next frame with its rows'
    /// frames, while a light series beside it stays held to the batch's end.
    #[test]
    fn a_heavy_series_goes_out_at_the_next_frame_and_a_light_one_waits() {
        use rerun::log::LogMsg;
        let (rec, storage) = rerun::RecordingStreamBuilder::new("columns_test").memory().unwrap();
        let mut c = Columns::new(false);
        let heavy = c.slot(&EntityPath::from("world/vessels/bowl/liquid"), Kind::Rows);
        let light = c.slot(&EntityPath::from("plots/vessels/bowl/volume"), Kind::Scalars);
        // 12 000 points (144 kB) a row: the second row takes the series past 256 kB.
        let cloud = rerun::Points3D::new((0..12_000).map(|k| [k as f32, 0.0, 0.0]));
        for frame in 0..3 {
            c.begin(&rec, frame, frame as f64 / 24.0).unwrap();
            c.row(heavy, rerun::AsComponents::as_serialized_batches(&cloud));
            c.scalar(light, frame as f64);
        }
        rec.flush_blocking().unwrap();
        // The frames of `path`'s rows in `msgs` (the SDK may cut a large send into chunks).
        let sent = |msgs: &[LogMsg], path: &str| -> Vec<i64> {
            msgs.iter()
                .filter_map(|m| match m {
                    LogMsg::ArrowMsg(_, a) => Some(rerun::log::Chunk::from_arrow_msg(a).unwrap()),
                    _ => None,
                })
                .filter(|c| c.entity_path() == &EntityPath::from(path))
                .flat_map(|c| c.timelines()[&"frame".into()].times_raw().to_vec())
                .collect()
        };
        let early = storage.take();
        // The heavy series' first two rows went out at frame 2's start; the third is held.
        assert_eq!(sent(&early, "world/vessels/bowl/liquid"), [0, 1]);
        assert!(sent(&early, "plots/vessels/bowl/volume").is_empty(), "the light series waits for its batch");
        c.close(&rec).unwrap();
        rec.flush_blocking().unwrap();
        let late = storage.take();
        assert_eq!(sent(&late, "world/vessels/bowl/liquid"), [2]);
        assert_eq!(sent(&late, "plots/vessels/bowl/volume"), [0, 1, 2]);
    }

    /// Without a viewer, a held series at rest sends nothing at the batches after its last
    /// change, and a series not held sends a chunk every batch; after close both read back
    /// every frame's value.
    #[test]
    fn a_held_series_at_rest_waits_through_the_batches_and_reads_back_whole() {
        use crate::logging::readback::Logged;
        let (rec, storage) = rerun::RecordingStreamBuilder::new("columns_test").memory().unwrap();
        let mut c = Columns::new(false);
        let (rest, every) = ("plots/vessels/cup/volume", "solver/uphold/cup/iterations");
        let held = c.slot(&EntityPath::from(rest), Kind::Scalars);
        let not_held = c.slot(&EntityPath::from(every), Kind::Scalars);
        let frames = 3 * BATCH_FRAMES as i64 + 100;
        // Filling for 100 frames, then at rest (a change of 0.5 at the start of the third batch).
        let value = |f: i64| (f.min(100) as f64) + if f >= 2 * BATCH_FRAMES as i64 + 10 { 0.5 } else { 0.0 };
        for f in 0..frames {
            c.begin(&rec, f, f as f64 / 24.0).unwrap();
            c.scalar(held, value(f));
            c.scalar(not_held, 3.0);
        }
        rec.flush_blocking().unwrap();
        let mut msgs = storage.take();
        let chunks = |msgs: &[rerun::log::LogMsg], path: &str| -> Vec<Vec<i64>> {
            msgs.iter()
                .filter_map(|m| match m {
                    rerun::log::LogMsg::ArrowMsg(_, a) => Some(rerun::log::Chunk::from_arrow_msg(a).unwrap()),
                    _ => None,
                })
                .filter(|c| c.entity_path() == &EntityPath::from(path))
                .map(|c| c.timelines()[&"frame".into()].times_raw().to_vec())
                .collect()
        };
        let b = BATCH_FRAMES as i64;
        // Batch 1 goes out (it changed); batch 2 is at rest and waits; batch 3 changed at its
        // frame 10 and goes out with batch 2's stretch.
        let early = chunks(&msgs, rest);
        assert_eq!(early.len(), 2, "{early:?}");
        assert!(early[0].iter().all(|&f| f < b) && early[1].iter().any(|&f| f >= 2 * b), "{early:?}");
        assert!(early[1].iter().any(|&f| (b..2 * b).contains(&f)), "batch 2's stretch goes with batch 3: {early:?}");
        assert_eq!(chunks(&msgs, every).len(), 3, "a series not held sends every batch");
        c.close(&rec).unwrap();
        rec.flush_blocking().unwrap();
        msgs.extend(storage.take());
        let logged = Logged::from_messages(msgs).unwrap();
        let back = logged.series(rest).unwrap();
        assert_eq!(back.len(), frames as usize);
        for (f, v) in back {
            assert_eq!(v.to_bits(), value(*f).to_bits(), "frame {f}");
        }
        assert_eq!(logged.series(every).unwrap().len(), frames as usize);
    }

    #[test]
    fn the_plots_series_are_held_but_the_bodies_and_the_drawn_count() {
        for p in [
            "plots/vessels/a/volume",
            "/plots/liquid/held",
            "plots/vessels/t/parts/2/volume",
            "plots/particles/airborne",
        ] {
            assert!(held(p), "{p}");
        }
        for p in
            ["plots/vessels/t/bodies/0/volume", "plots/particles/logged", "lut/cup/error", "solver/uphold/a/residual"]
        {
            assert!(!held(p), "{p}");
        }
    }

    /// Random series of few values (runs of every length, NaN, ±0) put frame by frame and read
    /// back with the stretches filled are what was put, frame for frame, batch after batch.
    #[test]
    fn held_rows_filled_back_are_every_frame_put() {
        let mut rng = crate::rng::SplitMix64::new(27);
        let alphabet = [0.0, -0.0, 1.5, f64::NAN, 1e-300, 7.0];
        for _ in 0..200 {
            let n = 1 + rng.below(60) as usize;
            let mut put_values = Vec::new();
            let mut v = alphabet[0];
            for _ in 0..n {
                if rng.unit() < 0.3 {
                    v = alphabet[rng.below(alphabet.len() as u64) as usize];
                }
                put_values.push(v);
            }
            // In batches of a random length, as flushes cut a run.
            let batch = 1 + rng.below(20) as usize;
            let mut sent = std::collections::BTreeMap::new();
            for (b, chunk) in put_values.chunks(batch).enumerate() {
                let mut c = Columns::new(false);
                let slot = c.slot(&EntityPath::from("plots/vessels/cup/volume"), Kind::Scalars);
                for (i, v) in chunk.iter().enumerate() {
                    put(&mut c, slot, (b * batch + i) as i64, *v);
                }
                sent.extend(rows(&c, slot));
            }
            assert!(sent.len() <= n);
            crate::logging::readback::fill_stretches(&mut sent);
            let back: Vec<u64> = sent.values().map(|v| v.to_bits()).collect();
            let want: Vec<u64> = put_values.iter().map(|v| v.to_bits()).collect();
            assert_eq!(sent.keys().copied().collect::<Vec<_>>(), (0..n as i64).collect::<Vec<_>>());
            assert_eq!(back, want);
        }
    }
}
