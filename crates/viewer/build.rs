//! The viewer's tests and binaries link MuJoCo's library when a build unifies in somalab's
//! `mujoco` feature (`--features somalab/mujoco`), which this crate cannot see: the directory
//! `MUJOCO_DYNAMIC_LINK_DIR` names goes into their run path whenever it is set (a run path to a
//! library nothing links costs nothing), so they start without `LD_LIBRARY_PATH`.

fn main() {
    println!("cargo:rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if let Some(dir) = std::env::var_os("MUJOCO_DYNAMIC_LINK_DIR") {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{}", dir.to_string_lossy());
    }
}
