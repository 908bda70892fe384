//! Writes the project's fixtures from their exact constructions in `tessera::geometry::shapes`:
//!
//! ```text
//! cargo run --example fixtures            # writes fixtures/saddle.json and fixtures/dome.json
//! ```
//!
//! - `saddle.json`: the paper-like freeform roof, about 30 × 24 m with a saddle point, bicubic,
//!   rational, non-uniform knots; about 1,500 triangles at the default 1,000 mm edge length.
//! - `dome.json`: an exact rational sphere patch (radius 25 m, latitudes 15°–60°, a quarter turn).

use std::path::Path;

use tessera::geometry::shapes;
use tessera::io::export::nurbs_json::write_native_json;

fn main() -> anyhow::Result<()> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures");
    std::fs::create_dir_all(&dir)?;
    write_native_json(&shapes::saddle(), "saddle", &dir.join("saddle.json"))?;
    write_native_json(&shapes::dome(), "dome", &dir.join("dome.json"))?;
    println!("wrote {}", dir.display());
    Ok(())
}
