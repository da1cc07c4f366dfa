//! Generates the scene parser from `grammar/scene.lalrpop` into `$OUT_DIR`.

fn main() {
    // A newly added .lalrpop file is not covered by lalrpop's own rerun directives.
    println!("cargo:rerun-if-changed=grammar");
    lalrpop::Configuration::new()
        .set_in_dir("grammar")
        .emit_rerun_directives(true)
        .process()
        .expect("the scene grammar failed to compile");
}
