//! Link MuJoCo's shared library where `sim/setup.sh` put it, and record its
//! folder as the binaries' run path, so that `ffp-sim` and the tests run
//! without LD_LIBRARY_PATH.

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
