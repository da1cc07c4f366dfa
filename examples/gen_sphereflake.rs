//! The SPD sphereflake of any size, as the SPD's `balls` program writes it:
//! `cargo run --release --example gen_sphereflake -- 5 > balls5.nff` (7,381 spheres at size 4,
//! 66,430 at size 5), or `-- 5 pov > balls5.pov` for POV-Ray.

#[path = "../benches/common/mod.rs"]
mod common;

fn main() {
    let mut args = std::env::args().skip(1);
    let size: u32 = args.next().and_then(|a| a.parse().ok()).unwrap_or(4);
    if args.next().as_deref() == Some("pov") {
        print!("{}", common::sphereflake_pov(size));
    } else {
        print!("{}", common::sphereflake_nff(size));
    }
}
