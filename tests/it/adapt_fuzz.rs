//! Property tests of `mjcontrol::adapt` on generated nestings and include
//! graphs: it never panics nor overflows a small stack, answers in bounded
//! time, refuses nesting exactly where MuJoCo 2.2.2 does, and refuses a
//! repeated include, so its output is never larger than its files.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use mjcontrol::adapt::{adapt_file, adapt_str};
use proptest::prelude::*;

/// MuJoCo 2.2.2's parser reads at most this many elements open at once.
const MAX_NESTING: usize = 98;

/// `f` on a thread with a 256 KiB stack, within `limit`.
fn bounded<T: Send + 'static>(limit: Duration, f: impl FnOnce() -> T + Send + 'static) -> T {
    let started = Instant::now();
    let out = std::thread::Builder::new()
        .stack_size(256 * 1024)
        .spawn(f)
        .unwrap()
        .join()
        .expect("adapt does not panic");
    assert!(started.elapsed() < limit, "took {:?}", started.elapsed());
    out
}

/// A nesting: per level, an element name and whether an empty sibling
/// comes before the next level.
fn nesting() -> impl Strategy<Value = Vec<(usize, bool)>> {
    prop_oneof![
        3 => prop::collection::vec((0..4usize, any::<bool>()), 0..120),
        1 => prop::collection::vec((0..4usize, any::<bool>()), 0..3000),
    ]
}

fn nested_text(levels: &[(usize, bool)]) -> String {
    const NAMES: [&str; 4] = ["body", "default", "frame", "worldbody"];
    let mut text = String::from("<mujoco>\n");
    for &(name, sibling) in levels {
        if sibling {
            text.push_str("<geom size=\"0.1\"/>");
        }
        text.push_str(&format!("<{}>\n", NAMES[name]));
    }
    for &(name, _) in levels.iter().rev() {
        text.push_str(&format!("</{}>", NAMES[name]));
    }
    text.push_str("</mujoco>\n");
    text
}

/// An include graph: for each of up to 6 files, the files it includes in
/// order (with repeats), each spelled `fK.xml` or `./fK.xml`.
fn graph() -> impl Strategy<Value = Vec<Vec<(usize, bool)>>> {
    (1..7usize).prop_flat_map(|n| {
        prop::collection::vec(prop::collection::vec((0..n, any::<bool>()), 0..4), n)
    })
}

/// Whether MuJoCo's walk from file 0 (depth first, in document order)
/// reaches some file twice.
fn repeats(graph: &[Vec<(usize, bool)>]) -> bool {
    let mut seen = vec![false; graph.len()];
    seen[0] = true;
    let mut pending: Vec<std::slice::Iter<'_, (usize, bool)>> = vec![graph[0].iter()];
    while let Some(iter) = pending.last_mut() {
        match iter.next() {
            Some(&(k, _)) => {
                if seen[k] {
                    return true;
                }
                seen[k] = true;
                pending.push(graph[k].iter());
            }
            None => {
                pending.pop();
            }
        }
    }
    false
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn nestings_are_adapted_or_refused_as_mujoco_refuses_them(levels in nesting()) {
        let text = nested_text(&levels);
        let result = bounded(Duration::from_secs(5), move || adapt_str(&text).map(|a| a.xml.len()));
        // <mujoco> and the levels are open at once.
        let deepest = 1 + levels.len();
        match result {
            Err(e) if deepest > MAX_NESTING => {
                prop_assert!(e.to_string().contains("Element nesting is too deep"), "{e}");
            }
            Err(e) => prop_assert!(!e.to_string().contains("nesting"), "{e}"),
            Ok(_) => prop_assert!(deepest <= MAX_NESTING),
        }
    }

    #[test]
    fn include_graphs_are_inlined_once_or_refused(graph in graph()) {
        static CASE: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "mjcontrol-adapt-graph-{}-{}",
            std::process::id(),
            CASE.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir).unwrap();
        let mut total = 0;
        for (k, includes) in graph.iter().enumerate() {
            let mut text = format!("<mujoco><!-- f{k} -->");
            for &(target, dotted) in includes {
                let prefix = if dotted { "./" } else { "" };
                text.push_str(&format!("<include file=\"{prefix}f{target}.xml\"/>"));
            }
            text.push_str("</mujoco>");
            total += text.len();
            std::fs::write(dir.join(format!("f{k}.xml")), text).unwrap();
        }
        let main = dir.join("f0.xml");
        let result = bounded(Duration::from_secs(5), move || adapt_file(&main));
        std::fs::remove_dir_all(&dir).unwrap();
        match result {
            Ok(adapted) => {
                prop_assert!(!repeats(&graph));
                prop_assert!(adapted.xml.len() <= total);
            }
            Err(e) => {
                prop_assert!(repeats(&graph), "{e}");
                prop_assert!(e.to_string().contains("already included"), "{e}");
            }
        }
    }
}
