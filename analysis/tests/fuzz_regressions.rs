//! Fuzzing in CI without libFuzzer: every committed seed of `fuzz/seeds/`
//! and every minimized crash found by `cargo fuzz` goes through the fuzz
//! targets' own entry points (`fuzz/src/lib.rs`, included below), which
//! panic on a crash or a broken invariant.
//!
//! A regression test is named after what broke and says why it exists;
//! its input is the minimized libFuzzer artifact, under
//! `tests/data/fuzz/` or inline.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::{Path, PathBuf};

#[path = "../../fuzz/src/lib.rs"]
mod entry;

/// The system allocator, noting the largest single request of each thread:
/// what libFuzzer's `-malloc_limit_mb=512` checks. `Vec::reserve` of a
/// lying length field touches no pages, so without this a test would not
/// notice. Per thread, so that parallel tests do not see each other's.
struct Tracking;

thread_local! {
    static LARGEST_ALLOCATION: Cell<usize> = const { Cell::new(0) };
}

/// The fuzz runs' `-malloc_limit_mb`.
const MALLOC_LIMIT_BYTES: usize = 512 << 20;

fn note(size: usize) {
    // `try_with`: nothing to note while the thread is being torn down.
    let _ = LARGEST_ALLOCATION.try_with(|l| l.set(l.get().max(size)));
}

unsafe impl GlobalAlloc for Tracking {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Tracking = Tracking;

/// Run `f` and check that no single allocation of this thread on the way
/// was above the fuzz limit.
fn within_malloc_limit(what: &str, f: impl FnOnce()) {
    LARGEST_ALLOCATION.with(|l| l.set(0));
    f();
    let largest = LARGEST_ALLOCATION.with(Cell::get);
    assert!(
        largest <= MALLOC_LIMIT_BYTES,
        "{what}: an allocation of {largest} bytes, above the fuzz limit of {MALLOC_LIMIT_BYTES}"
    );
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Run every file of `fuzz/seeds/TARGET/` through `run`.
fn seeds(target: &str, run: fn(&[u8])) {
    let dir = repo().join("fuzz/seeds").join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no seeds in {}", dir.display());
    for f in &files {
        let data = std::fs::read(f).unwrap();
        let name = f.display().to_string();
        within_malloc_limit(&name, || {
            let outcome = std::panic::catch_unwind(|| run(&data));
            assert!(outcome.is_ok(), "seed {name} crashed");
        });
    }
}

/// A minimized crash input kept under `tests/data/fuzz/`.
fn artifact(name: &str) -> Vec<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/fuzz")
        .join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn seeds_ros2msg_parse() {
    seeds("ros2msg_parse", entry::ros2msg_parse);
}

#[test]
fn seeds_cdr_decode() {
    seeds("cdr_decode", entry::cdr_decode);
}

#[test]
fn seeds_cdr_schema() {
    seeds("cdr_schema", entry::cdr_schema);
}

#[test]
fn seeds_ingest() {
    seeds("ingest", entry::ingest);
}

#[test]
fn seeds_ingest_ros1() {
    seeds("ingest_ros1", entry::ingest_ros1);
}

#[test]
fn seeds_ingest_sqlite3() {
    seeds("ingest_sqlite3", entry::ingest_sqlite3);
}

/// The seeds are real: each cdr_decode seed decodes, each ingest seed that
/// is not a truncated copy opens whole. Guards against seeds that rot into
/// inputs rejected at the first byte, which would fuzz nothing.
#[test]
fn seeds_are_valid_inputs() {
    for f in std::fs::read_dir(repo().join("fuzz/seeds/cdr_decode")).unwrap() {
        let data = std::fs::read(f.unwrap().path()).unwrap();
        let (schema_name, text) = entry::SCHEMAS[usize::from(data[0]) % entry::SCHEMAS.len()];
        let schema = puma_analyze::ros2msg::Schema::parse(schema_name, text).unwrap();
        puma_analyze::cdr::decode(&schema, &data[1..]).unwrap();
    }
    for f in std::fs::read_dir(repo().join("fuzz/seeds/ingest")).unwrap() {
        let path = f.unwrap().path();
        if path.extension().is_some_and(|e| e == "mcap") {
            let log = puma_analyze::ingest::Log::open(&path).unwrap();
            assert!(!log.is_partial(), "{}", path.display());
            assert!(log.message_count() > 0, "{}", path.display());
        }
    }
}

/// `p/T0` holds `T1[8] a` then `uint16 b`; each `Ti` holds `T(i+1)[8]`,
/// and the last holds `uint64[4294967295]`: a plain (fixed-size) type too
/// large for memory.
fn huge_plain_chain() -> String {
    let sep = "=".repeat(80);
    let mut text = "p/T1[8] a\nuint16 b\n".to_owned();
    for i in 1..12 {
        let body = if i < 11 {
            format!("p/T{}[8] a", i + 1)
        } else {
            "uint64[4294967295] x".to_owned()
        };
        text.push_str(&format!("{sep}\nMSG: p/T{i}\n{body}\n"));
    }
    text
}

/// The extractor's precomputed wire size of plain types saturates for a
/// type larger than memory; aligning the next field after it overflowed
/// `usize` (a panic with overflow checks, a wrong skip size without).
/// Found reading `plain_layouts` while writing the fuzz targets and
/// confirmed with the `cdr_schema` target: 12 sections deep, the fuzzer
/// did not reach it in 10 minutes.
#[test]
fn extractor_plain_layout_of_huge_fixed_arrays_saturates() {
    let text = huge_plain_chain();
    let schema = puma_analyze::ros2msg::Schema::parse("p/T0", &text).unwrap();
    let extractor = puma_analyze::cdr::Extractor::new(&schema, &["b"]).unwrap();
    let msg = [0u8, 1, 0, 0, 0, 0, 0, 0];
    let mut out = puma_analyze::cdr::Extracted::new();
    assert!(extractor.extract(&msg, &mut out).is_err());
    assert!(puma_analyze::cdr::decode(&schema, &msg).is_err());
    let mut input = format!("p/T0\n{text}").into_bytes();
    input.push(0);
    input.extend_from_slice(&msg);
    entry::cdr_schema(&input);
}

/// A zstd chunk whose header declares 654 MB uncompressed (under the 1 GiB
/// record limit) around 1 KB of data: `Log::open` reserved the declared
/// size before decompressing, so a file could make the reader take as much
/// memory as it claimed. Found by the `ingest` target on 1d6091d
/// (`-malloc_limit_mb=512`); fixed in 6f3b3fa (output reserved for a
/// plausible ratio first).
#[test]
fn zstd_chunk_with_a_lying_uncompressed_size_allocates_little() {
    within_malloc_limit("ingest-zstd-lying-size.mcap", || {
        entry::ingest(&artifact("ingest-zstd-lying-size.mcap"))
    });
}

/// The same through lz4: the fourth chunk of a file from the `mcap`
/// writer declares 973 MB for 1 KB. Found and fixed with the zstd case.
#[test]
fn lz4_chunk_with_a_lying_uncompressed_size_allocates_little() {
    within_malloc_limit("ingest-lz4-lying-size.mcap", || {
        entry::ingest(&artifact("ingest-lz4-lying-size.mcap"))
    });
}

/// After 6f3b3fa, a zstd chunk that did not decompress into the room for a
/// plausible ratio was retried with room for its declared size; a corrupt
/// chunk declaring 654 MB (the lying-size file above with its zstd data
/// scrambled) still reserved all of it. Found reading that fix and
/// confirmed with the `ingest` target (`-malloc_limit_mb=512`); the retry
/// now streams, growing with the output.
#[test]
fn corrupt_zstd_chunk_with_a_lying_uncompressed_size_allocates_little() {
    within_malloc_limit("ingest-zstd-corrupt-lying-size.mcap", || {
        entry::ingest(&artifact("ingest-zstd-corrupt-lying-size.mcap"))
    });
}

/// The streamed retry still reads a valid chunk whose ratio is beyond the
/// plausible one (4 MiB of zeros in one message: about 1000:1).
#[test]
fn zstd_chunk_beyond_the_plausible_ratio_reads_whole() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("zeros.mcap");
    let data = vec![0u8; 4 << 20];
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .chunk_size(Some(16 << 20))
        .create(std::io::BufWriter::new(
            std::fs::File::create(&path).unwrap(),
        ))
        .unwrap();
    let channel = w
        .add_channel(0, "/zeros", "octets", &Default::default())
        .unwrap();
    let header = mcap::records::MessageHeader {
        channel_id: channel,
        sequence: 0,
        log_time: 1,
        publish_time: 1,
    };
    w.write_to_known_channel(&header, &data).unwrap();
    w.finish().unwrap();
    drop(w);
    let log = puma_analyze::ingest::Log::open(&path).unwrap();
    assert!(!log.is_partial());
    let mut messages = log
        .messages(&puma_analyze::ingest::MessageFilter::new())
        .unwrap();
    let m = messages.next().unwrap().unwrap();
    assert_eq!(m.data, &data[..]);
    assert!(messages.next().is_none());
}
