//! Helpers shared by the `hoverlab` integration tests (included with `#[path]`).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The output of one `hoverlab` run.
pub struct Run {
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
}

impl Run {
    pub fn ok(&self) -> bool {
        self.code == Some(0)
    }
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_str(&self.stdout)
            .unwrap_or_else(|e| panic!("not JSON ({e}):\n{}\n{}", self.stdout, self.stderr))
    }
}

/// Run the built `hoverlab` binary.
pub fn hoverlab<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_hoverlab"))
        .args(args)
        .output()
        .expect("cannot run hoverlab");
    Run {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// `hoverlab estimate --input INPUT --filter mekf EXTRA…`: the single-filter run most tests make.
pub fn estimate_mekf(input: &str, extra: &[&str]) -> Run {
    let mut args = vec!["estimate", "--input", input, "--filter", "mekf"];
    args.extend_from_slice(extra);
    hoverlab(&args)
}

/// A file of the committed test data.
pub fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../replay/tests/data")
        .join(rel)
}

pub const BROAD_EXCERPT: &str = "broad/07_undisturbed_fast_rotation_B_excerpt_std.csv";
/// The same samples of BROAD trial 07 in BROAD's original HDF5 layout.
pub const BROAD_HDF5_EXCERPT: &str = "broad/07_undisturbed_fast_rotation_B_excerpt.hdf5";
pub const ULOG_EXCERPT: &str = "px4/sample_excerpt.ulg";

/// The developer data set (full recordings): `$HOVERLAB_DATA`, else `../shared/data` beside the checkout.
pub fn shared_data() -> PathBuf {
    match std::env::var_os("HOVERLAB_DATA") {
        Some(p) => PathBuf::from(p),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data"),
    }
}

/// A BROAD HDF5 file's arrays as stored, to compare with or to write again with changes.
pub struct Broad {
    /// the floating-point datasets: name, shape, values row by row
    pub floats: Vec<(String, Vec<u64>, Vec<f64>)>,
    /// `movement` as 0/1, `None` to leave it out
    pub movement: Option<Vec<u8>>,
    /// the `sampling_rate` attribute, `None` to leave it out
    pub rate: Option<f64>,
}

impl Broad {
    pub fn read(path: &Path) -> Self {
        let f = hdf5_reader::Hdf5File::open(path).unwrap();
        let floats = ["imu_gyr", "imu_acc", "imu_mag", "opt_quat", "opt_pos"]
            .iter()
            .map(|&n| {
                let ds = f.dataset(n).unwrap();
                let v: Vec<f64> = ds.read_array::<f64>().unwrap().iter().copied().collect();
                (n.to_string(), ds.shape().to_vec(), v)
            })
            .collect();
        let movement = f.dataset("movement").unwrap().read_raw_bytes().unwrap();
        let rate = f
            .root_group()
            .unwrap()
            .attribute("sampling_rate")
            .unwrap()
            .read_as_f64()
            .unwrap();
        Broad {
            floats,
            movement: Some(movement),
            rate: Some(rate),
        }
    }

    /// The floating-point dataset `name`.
    pub fn float(&mut self, name: &str) -> &mut (String, Vec<u64>, Vec<f64>) {
        self.floats.iter_mut().find(|d| d.0 == name).unwrap()
    }

    /// Write as a `_std.csv` at full precision (every double as Rust prints it, which parses back
    /// to the same double; `t_s = i / sampling_rate` as the HDF5 reader computes it), so that both
    /// readers give the same recording to the last bit.
    pub fn write_std_csv(&mut self, csv: &Path) {
        use std::fmt::Write as _;
        let rate = self.rate.unwrap();
        let movement = self.movement.clone().unwrap();
        let cols: Vec<(Vec<f64>, usize)> = ["imu_gyr", "imu_acc", "imu_mag", "opt_quat"]
            .iter()
            .map(|&n| {
                let d = self.float(n);
                (d.2.clone(), d.1[1] as usize)
            })
            .collect();
        let mut s = String::from(
            "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,quat_w,quat_x,quat_y,quat_z,movement\n",
        );
        let num = |x: f64| if x.is_nan() { "nan".to_string() } else { x.to_string() };
        for (i, m) in movement.iter().enumerate() {
            let _ = write!(s, "{}", num(i as f64 / rate));
            for (v, w) in &cols {
                for &x in &v[w * i..w * (i + 1)] {
                    let _ = write!(s, ",{}", num(x));
                }
            }
            let _ = writeln!(s, ",{m}");
        }
        std::fs::write(csv, s).unwrap();
    }
}

/// `hoverlab estimate --out` on a bad input: exit 1 with a message holding the file's path and
/// every piece of `wanted`, no panic, nothing on stdout and nothing written. Returns the message.
pub fn assert_estimate_rejects(path: &Path, wanted: &[&str]) -> String {
    let out = path.with_extension("out");
    let r = hoverlab(&[
        "estimate",
        "--input",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, Some(1), "{}: {}", path.display(), r.stderr);
    assert!(!r.stderr.contains("panicked"), "{}", r.stderr);
    assert!(r.stderr.contains(path.to_str().unwrap()), "{}", r.stderr);
    for w in wanted {
        assert!(r.stderr.contains(w), "{w:?} not in: {}", r.stderr);
    }
    assert!(r.stdout.is_empty(), "{}", r.stdout);
    assert!(!out.exists(), "output written despite the error");
    r.stderr
}

/// The filter entry `name` of a report's `filters`.
pub fn filter<'a>(report: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    report["filters"]
        .as_array()
        .and_then(|a| a.iter().find(|f| f["name"] == name))
        .unwrap_or_else(|| panic!("no filter {name} in {report}"))
}

/// One ULog record: (start, end, type) byte positions.
pub fn ulog_records(buf: &[u8]) -> Vec<(usize, usize, u8)> {
    let mut out = Vec::new();
    let mut pos = 16;
    while pos + 3 <= buf.len() {
        let size = u16::from_le_bytes([buf[pos], buf[pos + 1]]) as usize;
        let end = pos + 3 + size;
        assert!(end <= buf.len(), "test ULog is itself truncated");
        out.push((pos, end, buf[pos + 2]));
        pos = end;
    }
    out
}

/// The `sensor_combined` data records that end at or before byte `cut` (an independent count
/// from the record headers and the subscriptions).
pub fn imu_records_before(bytes: &[u8], cut: usize) -> usize {
    let records = ulog_records(bytes);
    let id = records
        .iter()
        .find(|&&(s, e, k)| k == b'A' && &bytes[s + 6..e] == b"sensor_combined")
        .map(|&(s, _, _)| u16::from_le_bytes([bytes[s + 4], bytes[s + 5]]))
        .unwrap();
    records
        .iter()
        .filter(|&&(s, e, k)| k == b'D' && e <= cut && u16::from_le_bytes([bytes[s + 3], bytes[s + 4]]) == id)
        .count()
}

/// The ULog without topic `name`: its subscription and data records removed (still a valid ULog).
pub fn ulog_without_topic(buf: &[u8], name: &str) -> Vec<u8> {
    let mut out = buf[..16].to_vec();
    let mut ids = Vec::new();
    for (s, e, kind) in ulog_records(buf) {
        let payload = &buf[s + 3..e];
        match kind {
            b'A' if &payload[3..] == name.as_bytes() => {
                ids.push(u16::from_le_bytes([payload[1], payload[2]]));
                continue;
            }
            b'D' if ids.contains(&u16::from_le_bytes([payload[0], payload[1]])) => continue,
            _ => {}
        }
        out.extend_from_slice(&buf[s..e]);
    }
    out
}

/// No panic text reached the user.
pub fn no_panic(r: &Run) {
    assert!(
        !r.stderr.contains("panicked") && !r.stderr.contains("RUST_BACKTRACE"),
        "{}",
        r.stderr
    );
}

/// The BROAD excerpt with its header line mapped by `header` and each data cell by
/// `edit(row, column)` (0-based; `None` keeps it), written to `dir/name`; the path.
pub fn broad_edit(
    dir: &Path,
    name: &str,
    header: &dyn Fn(&str) -> String,
    edit: &dyn Fn(usize, usize) -> Option<String>,
) -> String {
    let text = std::fs::read_to_string(data(BROAD_EXCERPT)).unwrap();
    let mut lines = text.lines();
    let mut out = vec![header(lines.next().unwrap())];
    for (i, l) in lines.enumerate() {
        let cells: Vec<String> = l
            .split(',')
            .enumerate()
            .map(|(c, v)| edit(i, c).unwrap_or_else(|| v.to_string()))
            .collect();
        out.push(cells.join(","));
    }
    let p = dir.join(name);
    std::fs::write(&p, out.join("\n") + "\n").unwrap();
    p.to_str().unwrap().to_string()
}
