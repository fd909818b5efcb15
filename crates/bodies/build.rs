//! With the `mujoco` feature, the directory `MUJOCO_DYNAMIC_LINK_DIR` names (where
//! scripts/setup-mujoco.sh put libmujoco) goes into the run path of this crate's tests and
//! benches, so they start without `LD_LIBRARY_PATH`.

fn main() {
    println!("cargo:rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if std::env::var_os("CARGO_FEATURE_MUJOCO").is_none() {
        return;
    }
    if let Some(dir) = std::env::var_os("MUJOCO_DYNAMIC_LINK_DIR") {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{}", dir.to_string_lossy());
    }
}
