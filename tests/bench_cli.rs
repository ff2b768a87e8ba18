//! `lucent bench` end to end on the built-in scene at a tiny size: the JSON holds every pass with
//! min <= median <= max, the TSD copy reference and blur/copy ratios; `--frames 0` and a missing
//! scene fail with one clear error line.

use std::path::PathBuf;
use std::process::{Command, Output};

use serde_json::Value;

fn lucent(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lucent")).current_dir(env!("CARGO_MANIFEST_DIR")).args(args).output().unwrap()
}

fn out_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/output/bench");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn f(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} is not a number in {v}"))
}

/// Checks a {median_ms, min_ms, max_ms} object and returns (min, median, max).
fn stats(v: &Value, what: &str) -> (f64, f64, f64) {
    let (lo, med, hi) = (f(v, "min_ms"), f(v, "median_ms"), f(v, "max_ms"));
    assert!(
        lo.is_finite() && lo >= 0.0 && lo <= med && med <= hi && hi.is_finite(),
        "{what}: min {lo} median {med} max {hi}"
    );
    (lo, med, hi)
}

fn assert_one_error_line(o: &Output, must_contain: &str) {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "expected exit 1, got {:?}; stderr: {stderr}", o.status);
    assert!(!stderr.contains("panicked"), "{stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "expected one error line: {stderr}");
    assert!(lines[0].starts_with("error: ") && lines[0].contains(must_contain), "{stderr}");
}

#[test]
fn bench_both_techniques_writes_consistent_json() {
    let json = out_dir().join("tiny.json");
    let _ = std::fs::remove_file(&json);
    let frames = 2;
    let o = lucent(&[
        "bench",
        "--width",
        "64",
        "--height",
        "48",
        "--map-resolution",
        "128",
        "--warmup",
        "1",
        "--frames",
        "2",
        "--technique",
        "baseline,tsd",
        "--json",
        json.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}\n{stdout}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout.contains("blur/copy") && stdout.contains("= tsd.blur[0] total") && stdout.contains("frame total"),
        "{stdout}"
    );

    let r: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(!r["device"].as_str().unwrap().is_empty());
    assert!(r["scene"].as_str().unwrap().starts_with("default"), "{}", r["scene"]);
    assert_eq!(
        (r["width"].as_u64(), r["height"].as_u64(), r["map_resolution"].as_u64()),
        (Some(64), Some(48), Some(128))
    );
    let runs = r["runs"].as_array().unwrap();
    let techniques: Vec<&str> = runs.iter().map(|x| x["technique"].as_str().unwrap()).collect();
    assert_eq!(techniques, ["baseline", "tsd"]);

    for run in runs {
        let t = run["technique"].as_str().unwrap();
        let passes = run["passes"].as_array().unwrap();
        let names: Vec<&str> = passes.iter().map(|p| p["name"].as_str().unwrap()).collect();
        for required in ["shadow[0]", "surface", "tonemap", "readback"] {
            assert!(names.contains(&required), "{t}: no pass {required} in {names:?}");
        }
        let (mut sum_lo, mut sum_hi) = (0.0, 0.0);
        for p in passes {
            let name = p["name"].as_str().unwrap();
            let (lo, _, hi) = stats(p, &format!("{t} {name}"));
            let samples = p["samples_ms"].as_array().unwrap();
            assert_eq!(samples.len(), frames, "{t} {name}");
            assert!(samples.iter().all(|s| (lo..=hi).contains(&s.as_f64().unwrap())), "{t} {name}: {samples:?}");
            // The copy reference is the bench's yardstick, not part of the frame.
            if !name.starts_with("tsd.copy[") {
                sum_lo += lo;
                sum_hi += hi;
            }
        }
        // The frame total is the per-frame sum of the technique's passes.
        let (lo, _, hi) = stats(&run["frame_gpu"], &format!("{t} frame_gpu"));
        assert!(
            lo >= sum_lo - 1e-9 && hi <= sum_hi + 1e-9 && lo > 0.0,
            "{t}: frame {lo}..{hi}, passes {sum_lo}..{sum_hi}"
        );
        let (_, wall, _) = stats(&run["frame_wall"], &format!("{t} frame_wall"));
        assert!((f(run, "gpu_coverage_of_wall") - f(&run["frame_gpu"], "median_ms") / wall).abs() < 1e-9);

        let tsd_objects = run["tsd_objects"].as_array().unwrap();
        if t == "baseline" {
            assert!(names.iter().all(|n| !n.starts_with("tsd.")), "baseline ran TSD passes: {names:?}");
            assert!(tsd_objects.is_empty());
            continue;
        }
        // The optimised path (the default) dilates in its irradiance pass and sums the levels in
        // tsd.final (`--tsd-reference` has tsd.dilate instead).
        for required in ["tsd.irradiance[0]", "tsd.final[0]", "tsd.copy[0]"] {
            assert!(names.contains(&required), "tsd: no pass {required} in {names:?}");
        }
        let blur_names: Vec<&str> = names.iter().copied().filter(|n| n.starts_with("tsd.blur[0].")).collect();
        assert!(!blur_names.is_empty() && blur_names.len().is_multiple_of(2), "{blur_names:?}");
        let group =
            run["groups"].as_array().unwrap().iter().find(|g| g["name"] == "tsd.blur[0]").expect("group tsd.blur[0]");
        assert_eq!(group["passes"].as_u64(), Some(blur_names.len() as u64));
        let (_, group_med, _) = stats(group, "group tsd.blur[0]");

        // The default scene has one TSD object, the sphere (object 0).
        assert_eq!(tsd_objects.len(), 1, "{tsd_objects:?}");
        let obj = &tsd_objects[0];
        assert_eq!(
            (obj["object"].as_u64(), obj["name"].as_str(), obj["map_resolution"].as_u64()),
            (Some(0), Some("sphere"), Some(128))
        );
        let copy = f(obj, "copy_median_ms");
        let copy_pass = passes.iter().find(|p| p["name"] == "tsd.copy[0]").unwrap();
        assert_eq!(copy, f(copy_pass, "median_ms"));
        assert!(copy > 0.0);
        let blurs = obj["blurs"].as_array().unwrap();
        assert_eq!(blurs.iter().map(|b| b["name"].as_str().unwrap()).collect::<Vec<_>>(), blur_names);
        for b in blurs {
            let pass = passes.iter().find(|p| p["name"] == b["name"]).unwrap();
            let ratio = f(b, "ratio_to_copy");
            assert!((ratio - f(pass, "median_ms") / copy).abs() <= 1e-9 * ratio.max(1.0), "{b}");
        }
        let (_, chain, _) = stats(&obj["chain_total"], "chain_total");
        assert_eq!(chain, group_med);
        let share = f(obj, "chain_share_of_frame");
        assert!(
            (share - chain / f(&run["frame_gpu"], "median_ms")).abs() < 1e-9 && share > 0.0 && share < 1.0,
            "share {share}"
        );
    }
}

#[test]
fn zero_frames_is_a_clear_error() {
    let json = out_dir().join("never.json");
    let _ = std::fs::remove_file(&json);
    let o = lucent(&["bench", "--frames", "0", "--json", json.to_str().unwrap()]);
    assert_one_error_line(&o, "--frames");
    assert!(!json.exists(), "no JSON may be written when nothing was timed");
}

#[test]
fn missing_scene_is_a_clear_error() {
    let o = lucent(&["bench", "does/not/exist.toml", "--frames", "1"]);
    assert_one_error_line(&o, "does/not/exist.toml");
}

/// `--serialize` times each pass alone on the host: every compute pass then takes real time
/// (on lavapipe the GPU timestamps of compute dispatches read near zero), and the passes cover
/// most of the wall-clock frame.
#[test]
fn serialized_timing_covers_compute_passes() {
    let json = out_dir().join("bench-serialized.json");
    let _ = std::fs::remove_file(&json);
    let o = lucent(&[
        "bench",
        "--width",
        "64",
        "--height",
        "48",
        "--map-resolution",
        "128",
        "--warmup",
        "1",
        "--frames",
        "2",
        "--technique",
        "tsd",
        "--serialize",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["timing"], "host-serialized");
    let run = &v["runs"][0];
    for p in run["passes"].as_array().unwrap() {
        let name = p["name"].as_str().unwrap();
        if name.starts_with("tsd.blur") || name.starts_with("tsd.copy") {
            assert!(p["min_ms"].as_f64().unwrap() > 0.05, "{name} took no time: {p}");
        }
    }
    assert!(f(run, "gpu_coverage_of_wall") > 0.5, "serialized passes should cover the frame: {run}");
}
