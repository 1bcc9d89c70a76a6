//! Compiles the C half of the test logger (a variadic function cannot be
//! defined in stable Rust).
fn main() {
    println!("cargo:rerun-if-changed=src/logger.c");
    cc::Build::new()
        .file("src/logger.c")
        .warnings(true)
        .compile("fmi2_testkit_logger");
}
