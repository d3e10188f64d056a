"""Benchmark: the store's two back ends — ``diphorm run`` into the GeoPackage and into PostGIS,
and ``diphorm store copy`` both ways.

A synthetic tiny site of D days (``diphorm sample --size tiny``) is run from an empty store
into ``SITE/diphorm.gpkg`` and into a schema of a throwaway PostgreSQL + PostGIS server
(``tests/pgserver.py``: ``initdb`` in a temporary folder, ``fsync = off``), alternately,
``--repeat`` times each; the run of each is a whole ``diphorm run`` process (``--no-products``:
the store's part, not the plots). Then the GeoPackage's record is copied into a new schema and
back into a new GeoPackage. The GeoPackage is the peer: the table gives PostGIS / GeoPackage.

Usage: python benchmarks/bench_store.py [--days 14] [--repeat 2] [--site DIR]
Prints a table and writes benchmarks/results/bench_store.json. Needs Debian's
postgresql-15 and postgresql-15-postgis-3, and psycopg2.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
DIPHORM = [sys.executable, "-m", "diphorm.core.cli"]
sys.path.insert(0, str(HERE.parent / "tests"))


def _timed(cmd, env) -> tuple[float, dict]:
    t0 = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if out.returncode != 0:
        sys.stderr.write(out.stderr)
        raise SystemExit(f"bench_store: {' '.join(map(str, cmd[2:5]))} failed")
    return wall, json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    from pgserver import PostgisServer, postgres_bindir

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--days", type=int, default=14)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--site", type=Path, default=Path("/tmp/diphorm_bench_store_site"))
    args = ap.parse_args(argv)
    bindir = postgres_bindir()
    if bindir is None:
        raise SystemExit("bench_store: PostgreSQL server binaries not found (apt install "
                         "postgresql-15 postgresql-15-postgis-3)")
    src = args.site
    if not (src / "site.toml").is_file():
        subprocess.run([*DIPHORM, "sample", str(src), "--size", "tiny", "--days",
                        str(args.days), "--seed", "5", "--quiet", "--json", "--workers", "1"],
                       check=True, stdout=subprocess.DEVNULL)
    server = PostgisServer(bindir)
    env = {**os.environ, **server.env}
    work = src.parent / (src.name + "_runs")
    runs = {"gpkg": [], "postgis": []}
    rows = None
    try:
        for k in range(args.repeat):
            for backend in ("gpkg", "postgis"):
                site = work / f"{backend}{k}"
                if site.exists():
                    shutil.rmtree(site)
                shutil.copytree(src, site, ignore=shutil.ignore_patterns(
                    "diphorm.gpkg*", "logs", "images", "products", "cache"))
                toml = site / "site.toml"
                toml.write_text(toml.read_text().replace("min_rating = 3", "min_rating = 1"))
                store = [] if backend == "gpkg" else ["--store", server.url]
                if backend == "postgis":
                    server.drop_schema("diphorm_" + "bench")
                    toml.write_text(toml.read_text() + '\n[store]\nschema = "diphorm_bench"\n')
                wall, s = _timed([*DIPHORM, "run", str(site), "--json", "--quiet",
                                  "--workers", "1", "--no-products", *store], env)
                runs[backend].append(wall)
        ref = work / "gpkg0"
        _, info = _timed([*DIPHORM, "store", "info", str(ref), "--json"], env)
        rows = sum(info["tables"].values())
        server.drop_schema("copied")
        to_pg, _ = _timed([*DIPHORM, "store", "copy", str(ref), "--to", server.url,
                           "--schema", "copied", "--json", "--quiet"], env)
        back = work / "back.gpkg"
        back.unlink(missing_ok=True)
        toml = ref / "site.toml"
        plain = toml.read_text()
        toml.write_text(plain + f'\n[store]\nurl = "{server.url}"\nschema = "copied"\n')
        to_gpkg, _ = _timed([*DIPHORM, "store", "copy", str(ref), "--to", str(back), "--json",
                             "--quiet"], env)
        toml.write_text(plain)
    finally:
        server.stop()
        shutil.rmtree(server.dir, ignore_errors=True)
    g, p = statistics.median(runs["gpkg"]), statistics.median(runs["postgis"])
    result = {"days": args.days, "repeat": args.repeat, "rows": rows,
              "run_gpkg_s": runs["gpkg"], "run_postgis_s": runs["postgis"],
              "run_ratio_postgis_over_gpkg": p / g, "copy_gpkg_to_postgis_s": to_pg,
              "copy_postgis_to_gpkg_s": to_gpkg}
    print(f"site: tiny, {args.days} days; record {rows} rows; {args.repeat} run(s) each "
          "(whole `diphorm run --no-products` processes, median)")
    print("what                          seconds   rows/s   PostGIS/GeoPackage")
    print(f"run into the GeoPackage       {g:8.1f}")
    print(f"run into PostGIS              {p:8.1f}              {p / g:5.2f}")
    print(f"copy GeoPackage → PostGIS     {to_pg:8.1f} {rows / to_pg:8.0f}")
    print(f"copy PostGIS → GeoPackage     {to_gpkg:8.1f} {rows / to_gpkg:8.0f}")
    out = HERE / "results" / "bench_store.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
