//! Makes rosrust's `rosmsg_include!` see exactly the message packages the nodes use: a folder
//! of links in OUT_DIR to this repository's `msg/` packages and the system's standard ones
//! (Debian's /usr/share/<pkg> or a ROS distribution's <prefix>/share/<pkg>). rosrust walks every
//! folder it is given, so it is never given /usr/share itself. Cargo reruns this (and so
//! regenerates the types) whenever a .msg changes.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};

const SYSTEM: [&str; 5] = ["std_msgs", "sensor_msgs", "geometry_msgs", "nav_msgs", "std_srvs"];

fn candidates() -> Vec<PathBuf> {
    let mut dirs = vec![];
    for var in ["ROS_PACKAGE_PATH", "CMAKE_PREFIX_PATH"] {
        println!("cargo:rerun-if-env-changed={var}");
        for p in env::var(var).unwrap_or_default().split(':').filter(|p| !p.is_empty()) {
            dirs.push(PathBuf::from(p));
            dirs.push(Path::new(p).join("share"));
        }
    }
    if let Ok(entries) = fs::read_dir("/opt/ros") {
        let mut distros: Vec<PathBuf> = entries.filter_map(|e| e.ok()).map(|e| e.path().join("share")).collect();
        distros.sort();
        dirs.extend(distros);
    }
    dirs.push(PathBuf::from("/usr/share"));
    dirs
}

fn link(target: &Path, link: &Path) {
    let _ = fs::remove_file(link);
    std::os::unix::fs::symlink(target, link).unwrap_or_else(|e| panic!("cannot link {}: {e}", link.display()));
}

fn main() {
    let manifest = PathBuf::from(env::var("CARGO_MANIFEST_DIR").unwrap());
    let repo_msg = manifest.join("../../msg").canonicalize().expect("the repository's msg/ folder");
    println!("cargo:rerun-if-changed={}", repo_msg.display());
    let out = PathBuf::from(env::var("OUT_DIR").unwrap()).join("msg_path");
    fs::create_dir_all(&out).unwrap();
    for entry in fs::read_dir(&repo_msg).unwrap() {
        let entry = entry.unwrap();
        if entry.path().is_dir() {
            println!("cargo:rerun-if-changed={}", entry.path().join("msg").display());
            link(&entry.path(), &out.join(entry.file_name()));
        }
    }
    let dirs = candidates();
    for pkg in SYSTEM {
        let found = dirs.iter().map(|d| d.join(pkg)).find(|p| p.join("msg").is_dir() || p.join("srv").is_dir());
        let found = found.unwrap_or_else(|| {
            panic!(
                "cannot find the ROS package {pkg} (looked for <dir>/{pkg}/msg in ROS_PACKAGE_PATH, \
                 CMAKE_PREFIX_PATH/share, /opt/ros/*/share and /usr/share): install ROS 1 messages first \
                 (scripts/install-deps.sh)"
            )
        });
        link(&found, &out.join(pkg));
    }
    println!("cargo:rustc-env=ROSRUST_MSG_PATH={}", out.display());
}
