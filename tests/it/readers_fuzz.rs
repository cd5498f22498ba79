//! Fuzz-style tests of the actions and trace readers: random bytes and
//! random mutations of good files, from a fixed seed. Every input must
//! give rows or an error, never a panic or a hang, and what is read must
//! be what the readers promise.

use std::io::Cursor;
use std::sync::mpsc;
use std::time::Duration;

use mjcontrol::files::{read_actions, read_actions_from, ActionsFile};
use mjcontrol::replay::{Actions, IntoActions};
use mjcontrol::trace::TraceReader;

use crate::support::trace_header;
use mjcontrol::Error;

/// A small seeded generator (xorshift64*).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    fn piece(&mut self) -> &'static [u8] {
        PIECES[self.below(PIECES.len())]
    }
}

/// Bytes and pieces that CSV readers trip over.
const PIECES: &[&[u8]] = &[
    b",",
    b"\n",
    b"\r\n",
    b"\r",
    b"\"",
    b"'",
    b" ",
    b"\t",
    b"0",
    b"1",
    b"-",
    b".",
    b"e",
    b"e-",
    b"inf",
    b"-inf",
    b"NaN",
    b"nan",
    b"1e999",
    b"-0",
    b"+1",
    b"1.5",
    b"18446744073709551616",
    b"\xEF\xBB\xBF",
    b"\xFF",
    b"\xC3",
    b"\xE2\x82",
    b"\0",
    b"a0",
    b"policy_step",
    b"qpos_0",
    b"cmd_qvel_",
    b"cmd_qvel_99",
    b"\"1\"",
    b",,",
    b"\n\n",
];

fn random_bytes(rng: &mut Rng) -> Vec<u8> {
    let mut bytes = Vec::new();
    for _ in 0..rng.below(60) {
        if rng.below(4) == 0 {
            bytes.push(rng.next() as u8);
        } else {
            bytes.extend_from_slice(rng.piece());
        }
    }
    bytes
}

fn mutate(rng: &mut Rng, good: &[u8]) -> Vec<u8> {
    let mut bytes = good.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(bytes.len() + 1);
        match rng.below(6) {
            0 if at < bytes.len() => bytes[at] = rng.next() as u8,
            1 => {
                let piece = rng.piece();
                bytes.splice(at..at, piece.iter().copied());
            }
            2 => {
                let end = (at + rng.below(20)).min(bytes.len());
                bytes.drain(at..end);
            }
            3 => bytes.truncate(at),
            4 => {
                let end = (at + rng.below(40)).min(bytes.len());
                let copy = bytes[at..end].to_vec();
                let to = rng.below(bytes.len() + 1);
                bytes.splice(to..to, copy);
            }
            _ => {
                // Replace a field with a piece.
                let end = bytes[at..]
                    .iter()
                    .position(|&b| b == b',' || b == b'\n')
                    .map_or(bytes.len(), |i| at + i);
                let piece = rng.piece();
                bytes.splice(at..end, piece.iter().copied());
            }
        }
    }
    bytes
}

fn good_actions(rng: &mut Rng, width: usize) -> Vec<u8> {
    let mut text = String::new();
    if rng.below(2) == 0 {
        let names: Vec<String> = (0..width).map(|i| format!("a{i}")).collect();
        text += &names.join(",");
        text += "\n";
    }
    for _ in 0..1 + rng.below(5) {
        let row: Vec<String> = (0..width)
            .map(|_| ((rng.next() % 2001) as f64 / 1000.0 - 1.0).to_string())
            .collect();
        text += &row.join(",");
        text += "\n";
    }
    text.into_bytes()
}

fn good_trace(rng: &mut Rng) -> Vec<u8> {
    let (nq, nv, nu) = (1 + rng.below(2), 1 + rng.below(2), rng.below(2));
    // Commanded velocities of some dofs, and a position target.
    let mut cmd: Vec<String> = (0..nv)
        .filter(|_| rng.below(2) == 0)
        .map(|d| format!("cmd_qvel_{d}"))
        .collect();
    if rng.below(2) == 0 {
        cmd.push("cmd_qpos_0".to_owned());
    }
    let mut text = trace_header(nq, nv, nu, &cmd) + "\n";
    for i in 0..1 + rng.below(6) {
        text += &format!("{},{},{}", i / 3, i % 3, i as f64 * 0.002);
        for _ in 0..nq + nv + nu + cmd.len() {
            text += &format!(",{}", (rng.next() % 1000) as f64 / 7.0);
        }
        text += "\n";
    }
    text.into_bytes()
}

/// The actions reader on `bytes`: rows of `width` finite numbers, or a
/// `BadInput` error with a line and a column. Returns whether it read
/// rows.
fn check_actions(bytes: &[u8], width: usize) -> bool {
    match read_actions_from(Cursor::new(bytes), "fuzz.csv", width) {
        Ok(rows) => {
            assert!(!rows.is_empty(), "{bytes:?}");
            for row in rows {
                assert_eq!(row.len(), width, "{bytes:?}");
                assert!(row.iter().all(|v| v.is_finite()), "{bytes:?}");
            }
            true
        }
        Err(Error::BadInput { line, column, .. }) => {
            assert!(line >= 1 && column >= 1, "{bytes:?}");
            false
        }
        Err(e) => panic!("{bytes:?}: not a BadInput: {e}"),
    }
}

/// The trace reader on `bytes`: rows of the header's width, or a
/// `BadInput` error. Returns the rows read.
fn check_trace(bytes: &[u8]) -> usize {
    let reader = match TraceReader::from_reader(Cursor::new(bytes), "fuzz.csv") {
        Ok(reader) => reader,
        // The header is the first line that is not blank.
        Err(Error::BadInput { .. }) => return 0,
        Err(e) => panic!("{bytes:?}: {e}"),
    };
    let (nq, nv, nu, ncmd) = (
        reader.nq(),
        reader.nv(),
        reader.nu(),
        reader.cmd_columns().len(),
    );
    assert!(reader.cmd_dofs().iter().all(|&d| d < nv));
    let mut rows = 0;
    for row in reader {
        match row {
            Ok(row) => {
                assert_eq!(
                    (
                        row.qpos.len(),
                        row.qvel.len(),
                        row.ctrl.len(),
                        row.cmd.len()
                    ),
                    (nq, nv, nu, ncmd),
                    "{bytes:?}"
                );
                rows += 1;
            }
            Err(Error::BadInput { line, column, .. }) => {
                assert!(line >= 2 && column >= 1, "{bytes:?}");
            }
            Err(e) => panic!("{bytes:?}: not a BadInput: {e}"),
        }
    }
    rows
}

/// Runs `cases` on a thread, failing if it does not finish in time (a
/// reader that loops).
fn within(seconds: u64, cases: impl FnOnce() + Send + 'static) {
    let (done, finished) = mpsc::channel();
    let worker = std::thread::spawn(move || {
        cases();
        let _ = done.send(());
    });
    match finished.recv_timeout(Duration::from_secs(seconds)) {
        Ok(()) => worker.join().unwrap(),
        // The worker panicked: report its panic.
        Err(mpsc::RecvTimeoutError::Disconnected) => {
            std::panic::resume_unwind(worker.join().unwrap_err())
        }
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("a reader did not finish in {seconds} s"),
    }
}

/// Cases per reader: a few thousand, well under a second in release.
const CASES: usize = 20_000;

#[test]
fn the_actions_reader_takes_any_bytes() {
    within(60, || {
        let mut rng = Rng(0x00AC_7105_F022);
        let mut read = 0;
        for case in 0..CASES {
            let width = 1 + rng.below(4);
            let bytes = match case % 3 {
                0 => random_bytes(&mut rng),
                _ => {
                    let good = good_actions(&mut rng, width);
                    mutate(&mut rng, &good)
                }
            };
            read += usize::from(check_actions(&bytes, width));
        }
        // Both ways out are exercised (fewer read since a last row
        // without its newline, as most cuts leave, is refused: about 6 %).
        assert!(
            read > CASES / 25 && read < CASES * 9 / 10,
            "{read} of {CASES} read"
        );
    });
}

#[test]
fn the_trace_reader_takes_any_bytes() {
    within(60, || {
        let mut rng = Rng(0x7EAC_E5F0_2200);
        let mut with_rows = 0;
        for case in 0..CASES {
            let bytes = match case % 3 {
                0 => random_bytes(&mut rng),
                _ => {
                    let good = good_trace(&mut rng);
                    mutate(&mut rng, &good)
                }
            };
            with_rows += usize::from(check_trace(&bytes) > 0);
        }
        assert!(with_rows > CASES / 10, "{with_rows} of {CASES} had rows");
    });
}

#[test]
fn good_files_read_back_and_files_on_disk_behave_as_in_memory() {
    let dir = std::env::temp_dir().join(format!("mjcontrol-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut rng = Rng(0x600D_F11E);
    for i in 0..200 {
        let width = 1 + rng.below(4);
        let good = good_actions(&mut rng, width);
        let rows = read_actions_from(Cursor::new(&good), "good.csv", width).unwrap();
        let path = dir.join(format!("a{i}.csv"));
        std::fs::write(&path, &good).unwrap();
        assert_eq!(read_actions(&path, width).unwrap(), rows);

        let trace = good_trace(&mut rng);
        let rows: Vec<_> = TraceReader::from_reader(Cursor::new(&trace), "good.csv")
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        let path = dir.join(format!("t{i}.csv"));
        std::fs::write(&path, &trace).unwrap();
        let on_disk = mjcontrol::trace::Trace::read(&path).unwrap();
        assert_eq!(on_disk.rows, rows);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// robosuite's default PandaOmron config, the good file the config fuzz
/// mutates.
const ROBOSUITE_CONFIG: &str = include_str!("../data/robosuite_default_pandaomron.json");

/// The config reader on `text`: a config, or an error of the config kinds;
/// never a panic. Returns whether it parsed.
fn check_config(text: &str) -> bool {
    match mjcontrol::config::ControllerConfig::from_json_str(text, "fuzz.json") {
        Ok(config) => {
            assert!(!config.parts.is_empty(), "{text:?}");
            true
        }
        Err(Error::Json { .. } | Error::Config { .. }) => false,
        Err(e) => panic!("{text:?}: not a config error: {e}"),
    }
}

#[test]
fn the_config_reader_takes_any_text_and_limits_size_and_depth() {
    within(60, || {
        let mut rng = Rng(0xC0F1_6000_1234);
        let mut parsed = 0;
        for case in 0..CASES / 4 {
            let bytes = match case % 4 {
                0 => random_bytes(&mut rng),
                _ => mutate(&mut rng, ROBOSUITE_CONFIG.as_bytes()),
            };
            parsed += usize::from(check_config(&String::from_utf8_lossy(&bytes)));
        }
        assert!(parsed > 0 && parsed < CASES / 4, "{parsed} parsed");
        // Deep nesting is an error (serde_json's depth limit), not a stack
        // overflow.
        let deep = format!(
            r#"{{"type": "JOINT_VELOCITY", "kp": {}1{}}}"#,
            "[".repeat(100_000),
            "]".repeat(100_000)
        );
        assert!(!check_config(&deep));
        // ... whose path is written once with its count, not 128 times.
        let err = mjcontrol::config::ControllerConfig::from_json_str(&deep, "deep.json")
            .unwrap_err()
            .chain();
        assert!(err.contains("kp[0]×12") && !err.contains("[0][0]"), "{err}");
    });
    // A file over the limit is refused before it is read: a 100 MB array
    // took 3.6 GB to reach its error.
    let path =
        std::env::temp_dir().join(format!("mjcontrol-big-config-{}.json", std::process::id()));
    let big = format!(
        r#"{{"type": "JOINT_VELOCITY", "kp": [{}1]}}"#,
        "1,".repeat(mjcontrol::config::MAX_CONFIG_BYTES as usize)
    );
    std::fs::write(&path, big).unwrap();
    let err = mjcontrol::config::ControllerConfig::from_path(&path).unwrap_err();
    assert!(
        err.chain().contains("larger than a config may be"),
        "{}",
        err.chain()
    );
    std::fs::remove_file(&path).unwrap();
}

/// The rows an [`ActionsFile`] streams, all of them.
fn streamed(file: &ActionsFile) -> Vec<Vec<f64>> {
    let mut stream = file.stream().unwrap().into_actions();
    let mut rows = Vec::new();
    while let Some(row) = stream.next_action() {
        rows.push(row.unwrap().to_vec());
    }
    rows
}

/// The streaming reader reads what the whole-file reader reads, and
/// refuses what it refuses with the same error, on good and mutated files.
#[test]
fn actions_streamed_from_a_file_are_the_actions_read_whole() {
    let dir = std::env::temp_dir().join(format!("mjcontrol-stream-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut rng = Rng(0x57EA_4ED0);
    let mut refused = 0;
    for i in 0..300 {
        let width = 1 + rng.below(4);
        let good = good_actions(&mut rng, width);
        let bytes = if i % 2 == 0 {
            good
        } else {
            mutate(&mut rng, &good)
        };
        let path = dir.join(format!("a{i}.csv"));
        std::fs::write(&path, &bytes).unwrap();
        match (read_actions(&path, width), ActionsFile::open(&path, width)) {
            (Ok(rows), Ok(file)) => {
                assert_eq!(file.rows(), rows.len(), "{bytes:?}");
                assert_eq!(streamed(&file), rows, "{bytes:?}");
            }
            (Err(whole), Err(streaming)) => {
                assert_eq!(whole.to_string(), streaming.to_string(), "{bytes:?}");
                refused += 1;
            }
            (whole, streaming) => panic!("{bytes:?}: {whole:?} but {streaming:?}"),
        }
    }
    assert!(refused > 10, "only {refused} of 300 refused");
    let _ = std::fs::remove_dir_all(&dir);
}
