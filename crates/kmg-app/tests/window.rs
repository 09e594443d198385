//! The real window: `kmg-studio --example hook --run --screenshot shot.png` under a display
//! (Xvfb with Mesa in CI, see `.ci/run`). Ignored by default because it needs a display; when it
//! is run (`cargo test -p kmg-app --test window -- --ignored`) it fails, never skips, when there
//! is no display or no GPU adapter.

use std::collections::HashSet;
use std::process::Command;

fn viewport_rect(stdout: &str) -> [u32; 4] {
    let line = stdout
        .lines()
        .find_map(|l| l.strip_prefix("viewport_px="))
        .unwrap_or_else(|| panic!("no viewport_px line in the output:\n{stdout}"));
    let v: Vec<u32> = line
        .split(',')
        .map(|x| x.trim().parse::<f64>().unwrap() as u32)
        .collect();
    [v[0], v[1], v[2], v[3]]
}

#[test]
#[ignore = "needs a display (run by .ci/run under Xvfb)"]
fn scripted_run_saves_a_colourful_screenshot() {
    assert!(
        std::env::var_os("DISPLAY").is_some() || std::env::var_os("WAYLAND_DISPLAY").is_some(),
        "no DISPLAY: run this test under xvfb-run (see .ci/run)"
    );
    let dir = std::env::temp_dir().join(format!("kmg-window-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let shot = dir.join("shot.png");
    let out = Command::new(env!("CARGO_BIN_EXE_kmg-studio"))
        .args(["--example", "hook", "--run", "--screenshot"])
        .arg(&shot)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("stdout:\n{stdout}\nstderr:\n{stderr}");
    assert!(out.status.success(), "kmg-studio failed: {:?}", out.status);
    assert!(stderr.contains("adapter"), "no GPU adapter reported");

    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&shot).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgba);
    let (w, h) = (info.width, info.height);
    let [x0, y0, x1, y1] = viewport_rect(&stdout);
    assert!(
        x0 < x1 && y0 < y1 && x1 <= w && y1 <= h,
        "viewport {x0},{y0},{x1},{y1} in {w}x{h}"
    );
    let mut colours = HashSet::new();
    let mut viridis_like = 0usize;
    for y in y0..y1 {
        for x in x0..x1 {
            let i = 4 * (y as usize * w as usize + x as usize);
            let px = [buf[i], buf[i + 1], buf[i + 2]];
            colours.insert(px);
            // The converged hook is mostly high-q triangles: yellow-green (red and green high,
            // blue low).
            if px[1] > 150 && px[2] < 120 {
                viridis_like += 1;
            }
        }
    }
    let area = ((x1 - x0) * (y1 - y0)) as usize;
    assert!(
        colours.len() > 200,
        "only {} distinct colours",
        colours.len()
    );
    assert!(
        viridis_like > area / 10,
        "only {viridis_like} of {area} viewport pixels have the colours of good triangles"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
