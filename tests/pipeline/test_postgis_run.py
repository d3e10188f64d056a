"""``diphorm run`` into a shared PostGIS store (issue 14) on the week-long tiny site, against a real
PostgreSQL + PostGIS server: the same record as the GeoPackage, the copy back, one run per site,
no password anywhere, and a database restarted in the middle of a run."""

from __future__ import annotations

import contextlib
import io
import json
import os
import subprocess
import sys
import time

import pytest

from diphorm.core.cli import main
from diphorm.core.store import Store, latest_version

from .helpers import assert_same_record, canonical_record, copy_site

PASSWORD = "Pw-never-shown-42"
LATEST = latest_version()


def _site(week_site, dst, postgis_server=None, schema=None):
    """A private copy of the week site (every day usable, as in test_run_site), its store in
    ``schema`` of the test server when given."""
    site = copy_site(week_site, dst)
    toml = site / "site.toml"
    text = toml.read_text().replace("min_rating = 3", "min_rating = 1")
    if schema is not None:
        text += f'\n[store]\nurl = "{postgis_server.url}"\nschema = "{schema}"\n'
    toml.write_text(text)
    return site


def _cli(*argv):
    """``diphorm …`` in this process: ``(exit status, stdout, stderr)``."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(list(map(str, argv)))
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def reference(week_site, tmp_path_factory):
    """The record of an uninterrupted run into the GeoPackage: ``(site folder, record)``."""
    site = _site(week_site, tmp_path_factory.mktemp("gpkg") / "site")
    rc, out, err = _cli("run", site, "--json", "--quiet", "--workers", 1)
    assert rc == 0, err
    with Store.open(site / "diphorm.gpkg", create=False) as s:
        return site, canonical_record(s, site)


def _pg_record(postgis_server, schema, site_root):
    with Store.open_postgis(postgis_server.url, schema, create=False) as s:
        return canonical_record(s, site_root)


def _assert_same(got, want):
    assert_same_record(got, want)


def test_a_run_into_postgis_is_the_geopackage_run(postgis_server, week_site, reference,
                                                  tmp_path):
    """Same rows and values in every table; nothing written to a GeoPackage; a second run
    does nothing; ``store copy`` back to a GeoPackage gives the reference record again."""
    ref_site, want = reference
    schema = "run_equal"
    site = _site(week_site, tmp_path / "site", postgis_server, schema)
    try:
        rc, out, err = _cli("run", site, "--json", "--quiet", "--workers", 1)
        assert rc == 0, err
        assert json.loads(out)["pairs"] >= 2
        assert not (site / "diphorm.gpkg").exists()
        got = _pg_record(postgis_server, schema, site)
        assert got["series"] and got["pair_nodes"] and got["nodes"]
        _assert_same(got, want)
        rc, out, _ = _cli("run", site, "--json", "--quiet", "--workers", 1, "--no-products")
        assert rc == 0 and json.loads(out)["pairs"] == 0
        _assert_same(_pg_record(postgis_server, schema, site), want)

        rc, out, err = _cli("store", "info", site, "--json")
        info = json.loads(out)
        assert info["backend"] == "postgis" and info["schema_version"] == LATEST
        assert info["tables"]["pair_nodes"] == len(want["pair_nodes"])
        assert info["tables"]["runs"] == 2

        back = tmp_path / "back.gpkg"
        rc, out, err = _cli("store", "copy", site, "--to", back, "--json")
        assert rc == 0, err
        assert json.loads(out)["tables"]["series"] == len(want["series"])
        with Store.open(back, create=False) as s:
            _assert_same(canonical_record(s, site), want)
        rc, out, err = _cli("store", "copy", site, "--to", back)
        assert rc == 2 and "already holds a record" in err
    finally:
        postgis_server.drop_schema(schema)


def test_store_copy_and_migrate_from_the_command_line(postgis_server, reference):
    """GeoPackage → PostGIS with ``--to URL --schema``; migrate on both back ends."""
    ref_site, want = reference
    schema = "copied_in"
    try:
        rc, out, err = _cli("store", "copy", ref_site, "--to", postgis_server.url, "--schema",
                            schema, "--json")
        assert rc == 0, err
        s = json.loads(out)
        assert s["to"] == f"{postgis_server.url} (schema {schema})"
        _assert_same(_pg_record(postgis_server, schema, ref_site), want)
        rc, out, err = _cli("store", "migrate", ref_site, "--json")
        assert rc == 0 and json.loads(out)["from"] == json.loads(out)["to"] == LATEST
        # a new PostGIS store (the site's default schema) is created and migrated
        rc, out, err = _cli("store", "migrate", ref_site, "--store", postgis_server.url,
                            "--json")
        assert rc == 0, err
        m = json.loads(out)
        assert (m["backend"], m["from"], m["to"]) == ("postgis", 0, LATEST)
        assert "(schema diphorm_synthetic_landslide_perarolo_di_cadore_seed_3)" in m["store"]
        rc, out, err = _cli("store", "copy", ref_site, "--to", "elsewhere.txt")
        assert rc == 2 and "a file ending in .gpkg" in err
    finally:
        postgis_server.drop_schema(schema)
        postgis_server.drop_schema("diphorm_synthetic_landslide_perarolo_di_cadore_seed_3")


def test_two_runs_of_one_site_the_second_refuses(postgis_server, week_site, tmp_path):
    """The site's folder on two machines, one PostGIS store: while a run holds the schema's
    lock, a second run (not stopped by the folder's file lock: another folder) is refused with
    a message that says who holds it; another site runs meanwhile."""
    schema = "locked_site"
    one = _site(week_site, tmp_path / "machine1", postgis_server, schema)
    two = _site(week_site, tmp_path / "machine2", postgis_server, schema)
    other = _site(week_site, tmp_path / "other", postgis_server, "other_site")
    try:
        rc, _, err = _cli("store", "migrate", one)
        assert rc == 0, err
        with Store.open_postgis(postgis_server.url, schema) as holder, \
                holder.exclusive("a run of machine 1"):
            rc, out, err = _cli("run", two, "--quiet", "--json", "--workers", 1)
            assert rc == 2
            msg = json.loads(out)["error"]
            assert msg.startswith("a run of Synthetic landslide")
            assert "another diphorm run writes the PostGIS store" in msg
            assert f"(schema {schema})" in msg and "server process" in msg
            rc, out, err = _cli("run", other, "--quiet", "--json", "--workers", 1,
                                "--no-products")
            assert rc == 0, err
            assert json.loads(out)["pairs"] >= 2
        with Store.open_postgis(postgis_server.url, schema) as s:  # nothing was written
            assert s.query("SELECT count(*) FROM runs")[0][0] == 0
    finally:
        postgis_server.drop_schema(schema)
        postgis_server.drop_schema("other_site")


def test_a_password_is_refused_and_never_printed(postgis_server, week_site, tmp_path):
    site = _site(week_site, tmp_path / "site")
    toml = site / "site.toml"
    plain = toml.read_text()
    urls = (f"postgresql://diphorm:{PASSWORD}@localhost/centre",
            f"postgresql:///centre?service=x&password={PASSWORD}")
    for url in urls:
        toml.write_text(plain + f'\n[store]\nurl = "{url}"\n')
        for command in (("run", site, "--json"), ("store", "info", site, "--json"),
                        ("ingest", site, "--json")):
            rc, out, err = _cli(*command)
            assert rc == 2
            assert "key 'store.url': the store URL contains a password" in err
            assert "PGPASSWORD" in err and ".pgpass" in err
            assert PASSWORD not in out + err
        toml.write_text(plain)
        rc, out, err = _cli("run", site, "--json", "--store", url)
        assert rc == 2 and "--store: the store URL contains a password" in err
        assert PASSWORD not in out + err
    assert not (site / "diphorm.gpkg").exists()
    for f in site.rglob("*"):
        if f.is_file() and f.stat().st_size < 5_000_000:
            assert PASSWORD.encode() not in f.read_bytes(), f


def _count_pairs(postgis_server, schema) -> int:
    with postgis_server.connect() as con:
        cur = con.cursor()
        cur.execute("SELECT to_regclass(%s)", (f"{schema}.pairs",))
        if cur.fetchone()[0] is None:
            return 0
        cur.execute(f"SELECT count(*) FROM {schema}.pairs")
        return cur.fetchone()[0]


def test_the_database_restarted_mid_run(postgis_server, week_site, reference, tmp_path):
    """``pg_ctl restart`` while the run computes its pairs: the run stops with a one-line
    message (exit 2, no traceback); the store holds only whole steps; the next run completes
    it, and the record equals the uninterrupted GeoPackage run's."""
    _, want = reference
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON") or
           k == "PYTHONPATH"}
    interrupted = 0
    for attempt in range(3):
        schema = f"restarted_{attempt}"
        site = _site(week_site, tmp_path / f"site{attempt}", postgis_server, schema)
        cmd = [sys.executable, "-m", "diphorm.core.cli", "run", str(site), "--quiet",
               "--workers", "1"]
        try:
            proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                    env=env, text=True)
            t0 = time.monotonic()
            while _count_pairs(postgis_server, schema) < 2 and proc.poll() is None and \
                    time.monotonic() - t0 < 300:
                time.sleep(0.05)
            postgis_server.restart()
            _, err = proc.communicate(timeout=300)
            if proc.returncode != 0:
                interrupted += 1
                assert proc.returncode == 2, err
                assert "Traceback" not in err
                assert "the connection to the PostGIS store postgresql:///?service=" \
                       f"diphorm_test (schema {schema}) was lost" in err
                assert "what was committed is kept; run again" in err
                with Store.open_postgis(postgis_server.url, schema, create=False) as s:
                    # whole pairs only: every pair that is 'done' has all its nodes
                    for pid, n in s.query("SELECT id, n_nodes FROM pairs WHERE status = "
                                          "'done'"):
                        k = s.query("SELECT count(*) FROM pair_nodes WHERE pair_id = ?",
                                    (pid,))[0][0]
                        assert k == n
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env)
            _assert_same(_pg_record(postgis_server, schema, site), want)
        finally:
            postgis_server.drop_schema(schema)
        if interrupted:
            break
    assert interrupted, "the run finished before the restart three times: make the site larger"


@pytest.mark.filterwarnings("ignore:make_current is deprecated:DeprecationWarning")
def test_a_dask_run_into_postgis_is_the_local_run_into_the_geopackage(postgis_server, week_site,
                                                                      reference, tmp_path):
    """Both back ends of issue 14 at once: the units on a real dask LocalCluster of two worker
    processes, the record in PostGIS — the same rows and values as the local executor into the
    GeoPackage (the reference), table by table."""
    _, want = reference
    schema = "dask_equal"
    site = _site(week_site, tmp_path / "site", postgis_server, schema)
    try:
        rc, out, err = _cli("run", site, "--json", "--quiet", "--executor", "dask",
                            "--workers", 2)
        assert rc == 0, err
        assert json.loads(out)["pairs"] >= 2 and not json.loads(out)["failed"]
        assert not (site / "diphorm.gpkg").exists()
        _assert_same(_pg_record(postgis_server, schema, site), want)
    finally:
        postgis_server.drop_schema(schema)
