//! `gianduja replay` and `controller show --svg`: the page, opened in headless Chromium, draws
//! the robots where the trace puts them, at the tick asked for; PNG frames draw the same; the
//! diagrams are SVG. `scripts/test.sh` installs Chromium.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{gianduja, temp_dir};
use designer::view::replay::{self, Trace, View};

/// A Gianduja2 controller for beacon-stop: explore, stop on white and broadcast there.
const STRING: &str = "--nstates 2 --s0 0 --rwm0 20 --brd0 0 --n0 1 --n0x0 0 --c0x0 2 --p0x0 1 --s1 1 --brd1 10";

fn traced(dir: &Path) -> (PathBuf, PathBuf, Trace) {
    let c = common::import(dir, "c", "gianduja2", STRING);
    let (trace, page) = (dir.join("run.jsonl"), dir.join("run.html"));
    let out = gianduja(&[
        "evaluate",
        &c,
        "--mission",
        "beacon-stop",
        "--runs",
        "1",
        "--seed",
        "4",
        "--trace",
        trace.to_str().unwrap(),
        "--replay",
        page.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let parsed = replay::read(&std::fs::read_to_string(&trace).unwrap(), "run.jsonl").unwrap();
    (trace, page, parsed)
}

/// Decodes a PNG into (width, height, RGBA pixels).
fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    let rgba: Vec<u8> = buf[..info.buffer_size()]
        .chunks(channels)
        .flat_map(|p| [p[0], p[1], p[2], if channels == 4 { p[3] } else { 255 }])
        .collect();
    (info.width, info.height, rgba)
}

fn pixel(image: &(u32, u32, Vec<u8>), x: f64, y: f64) -> [u8; 3] {
    let (w, _, data) = image;
    let (i, j) = (x.floor() as usize, y.floor() as usize);
    let o = (j * *w as usize + i) * 4;
    [data[o], data[o + 1], data[o + 2]]
}

fn near(a: [u8; 3], b: [u8; 3]) -> bool {
    a.iter().zip(&b).all(|(x, y)| x.abs_diff(*y) <= 12)
}

/// How many robots of step `index` are drawn in their behaviour's colour at their position.
fn robots_drawn(image: &(u32, u32, Vec<u8>), trace: &Trace, index: usize) -> usize {
    let view = View::of(&trace.mission, replay::SIZE);
    trace.steps[index]
        .robots
        .iter()
        .filter(|r| {
            let (x, y) = view.pixel(r.x, r.y);
            near(pixel(image, x, y), replay::body_colour(r.behaviour))
        })
        .count()
}

fn screenshot(dir: &Path, page: &Path, tick: u32) -> (u32, u32, Vec<u8>) {
    let shot = dir.join(format!("shot-{tick}.png"));
    let profile = dir.join(format!("profile-{tick}"));
    let out = Command::new("chromium")
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--force-device-scale-factor=1",
            "--window-size=1080,730",
            "--virtual-time-budget=5000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}#tick={tick}", page.display()))
        .output()
        .expect("these tests need Chromium (Debian: chromium; scripts/test.sh installs it)");
    assert!(shot.exists(), "no screenshot: {}", String::from_utf8_lossy(&out.stderr));
    decode(&shot)
}

#[test]
fn the_page_draws_the_robots_where_the_trace_puts_them() {
    let dir = temp_dir("replay-page");
    let (_, page, trace) = traced(&dir);
    let html = std::fs::read_to_string(&page).unwrap();
    // Self-contained: nothing fetched from anywhere.
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http") && !html.contains("@import"));
    assert!(html.len() < 2 << 20, "{} bytes", html.len());
    let robots = trace.steps[0].robots.len();
    assert_eq!(robots, 20);

    let early = screenshot(&dir, &page, 100);
    assert_eq!((early.0, early.1), (1080, 730));
    assert!(robots_drawn(&early, &trace, 99) >= robots - 1, "{} of {robots}", robots_drawn(&early, &trace, 99));
    let late = screenshot(&dir, &page, 1000);
    assert!(robots_drawn(&late, &trace, 999) >= robots - 1, "{} of {robots}", robots_drawn(&late, &trace, 999));
    // The robots moved: where a robot stood at tick 100 and none stands at tick 1000, the floor
    // shows again.
    let view = View::of(&trace.mission, replay::SIZE);
    let r = 0.035;
    let vacated: Vec<_> = trace.steps[99]
        .robots
        .iter()
        .filter(|a| trace.steps[999].robots.iter().all(|b| (a.x - b.x).hypot(a.y - b.y) > 4.0 * r))
        .filter(|a| trace.steps[999].beacon.is_none_or(|(x, y, _)| (a.x - x).hypot(a.y - y) > 4.0 * r))
        .collect();
    assert!(!vacated.is_empty(), "no robot moved away: the test cannot tell ticks apart");
    for a in vacated {
        let (x, y) = view.pixel(a.x, a.y);
        let c = pixel(&late, x, y);
        assert!(c[0] == c[1] && c[1] == c[2], "tick 1000 still shows a robot at tick 100's place: {c:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn frames_and_diagrams_are_drawn() {
    let dir = temp_dir("replay-frames");
    let (trace_file, _, trace) = traced(&dir);
    let frames = dir.join("frames");
    let out =
        gianduja(&["replay", trace_file.to_str().unwrap(), "--frames", frames.to_str().unwrap(), "--every", "400"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let names = || {
        let mut names: Vec<String> = std::fs::read_dir(&frames)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    // Every 400th step, and the last one (its final score).
    assert_eq!(names(), ["frame-0001.png", "frame-0401.png", "frame-0801.png", "frame-1200.png"]);
    let image = decode(&frames.join("frame-0401.png"));
    assert_eq!((image.0, image.1), (replay::SIZE, replay::SIZE));
    assert!(robots_drawn(&image, &trace, 400) >= 19);
    // Another stride replaces the frames instead of mixing with them; other files stay.
    std::fs::write(frames.join("notes.txt"), "mine").unwrap();
    // A file named like a frame is refused, as a video's glob would take it in.
    std::fs::write(frames.join("frame-notes.png"), "mine too").unwrap();
    let every_600 =
        || gianduja(&["replay", trace_file.to_str().unwrap(), "--frames", frames.to_str().unwrap(), "--every", "600"]);
    let out = every_600();
    assert!(String::from_utf8_lossy(&out.stderr).contains("frame-notes.png is there and is not a frame"));
    std::fs::remove_file(frames.join("frame-notes.png")).unwrap();
    let out = every_600();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(names(), ["frame-0001.png", "frame-0601.png", "frame-1200.png", "notes.txt"]);

    // Diagrams: a PFSM by our own layout, a network as its weights.
    let c = common::import(&dir, "d", "gianduja2", STRING);
    let svg = dir.join("d.svg");
    let out = gianduja(&["controller", "show", &c, "--svg", svg.to_str().unwrap(), "--renderer", "own"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("drawn by gianduja's own layout"));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("S0: exploration") && text.contains("S1: stop"), "{text}");
    assert_eq!(text.matches("marker-end").count(), 1);
    let net = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/golden/evocom2-v1.gfsm");
    let out = gianduja(&["controller", "show", net.to_str().unwrap(), "--svg", dir.join("net.svg").to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("heat map"));
    std::fs::remove_dir_all(&dir).unwrap();
}
