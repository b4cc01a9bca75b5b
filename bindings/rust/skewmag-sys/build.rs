// Finds libskewmag for linking, in this order:
//   1. SKEWMAG_LIB_DIR: a directory holding libskewmag.so (a CMake build's
//      src/ directory, or an installed prefix's lib/).
//   2. The CMake build tree of this checkout, build/default/src (the
//      `default` preset), when it holds the library.
//   3. Nothing: the linker's default search path (an installed libskewmag in
//      /usr/lib or /usr/local/lib).
// SKEWMAG_STATIC=1 links libskewmag.a instead (then the C++ runtime too).
use std::env;
use std::path::PathBuf;

fn main() {
    println!("cargo:rerun-if-env-changed=SKEWMAG_LIB_DIR");
    println!("cargo:rerun-if-env-changed=SKEWMAG_STATIC");
    println!("cargo:rerun-if-changed=build.rs");

    let manifest = PathBuf::from(env::var("CARGO_MANIFEST_DIR").unwrap());
    let tree = manifest.join("../../../build/default/src");
    let dir = match env::var_os("SKEWMAG_LIB_DIR") {
        Some(d) if !d.is_empty() => Some(PathBuf::from(d)),
        _ if tree.join("libskewmag.so").exists() => Some(tree),
        _ => None,
    };
    if let Some(dir) = &dir {
        println!("cargo:rustc-link-search=native={}", dir.display());
        // Exposed to dependents as DEP_SKEWMAG_LIB_DIR (links = "skewmag").
        println!("cargo:lib_dir={}", dir.display());
    }
    if env::var("SKEWMAG_STATIC").map(|v| v == "1").unwrap_or(false) {
        println!("cargo:rustc-link-lib=static=skewmag");
        println!("cargo:rustc-link-lib=dylib=stdc++");
        println!("cargo:rustc-link-lib=dylib=m");
    } else {
        println!("cargo:rustc-link-lib=dylib=skewmag");
    }
}
