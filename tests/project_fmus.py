"""The FMUs the workspace builds: every `fmu-*` crate's archive in dist/
(found by the generation tool its modelDescription.xml names), so tests
that iterate over them pick up a new FMU without being edited."""

from pathlib import Path

from fmpy import read_model_description

ROOT = Path(__file__).resolve().parent.parent
GENERATOR = "build.rs (model-description crate)"


def project_fmus() -> list[Path]:
    crates = sorted(p.parent.name for p in ROOT.glob("fmu-*/Cargo.toml"))
    fmus = [path for path in sorted((ROOT / "dist").glob("*.fmu"))
            if GENERATOR in (read_model_description(str(path)).generationTool or "")]
    if len(fmus) != len(crates):
        raise RuntimeError(f"{len(crates)} fmu-* crates ({crates}) but {len(fmus)} packaged "
                           "FMUs in dist/: run `cargo xtask package`")
    return fmus
