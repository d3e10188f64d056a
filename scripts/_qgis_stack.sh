# The QGIS environment's packages (DESIGN §2), one list for scripts/setup (this machine) and
# scripts/make-chroot (a Debian chroot with a newer QGIS). Sourced, not run.

# Debian's QGIS and geo stack.
qgis_apt_pkgs=(qgis python3-qgis qgis-providers \
  python3-numpy python3-scipy python3-opencv python3-skimage python3-rasterio python3-geopandas \
  python3-shapely python3-pyproj python3-matplotlib python3-fiona python3-pil python3-pytest \
  python3-sklearn \
  python3-venv python3-pip gdal-bin proj-bin \
  python3-distributed python3-psycopg2 postgresql postgresql-postgis)
# (the last four: issue 14's dask executor and PostGIS store; the tests start their own
# throwaway PostgreSQL server, tests/pgserver.py — nothing is started system-wide)
# Pure-Python extras: from Debian where it has them, else pip installs them into the venv.
qgis_apt_optional=(python3-defusedxml python3-piexif python3-exifread python3-pyftpdlib)
# From PyPI into the --system-site-packages venv: what Debian lacks and that does not link GDAL.
qgis_pip_pkgs=("laspy>=2.4" "lazrs>=0.5" "pytest-qgis==2.1.0" defusedxml piexif exifread pyftpdlib)

# Run with the venv's Python, prints pip constraints: everything Debian provides pinned to
# Debian's version, so pip never replaces a compiled Debian module.
qgis_constraints_py='
import importlib.metadata as md
for name in ("numpy", "scipy", "opencv-python", "rasterio", "shapely", "pyproj", "fiona",
             "geopandas", "matplotlib", "scikit-image", "scikit-learn", "Pillow", "pytest"):
    try:
        print(f"{name}=={md.version(name)}")
    except md.PackageNotFoundError:
        pass
# never let a wheel that links its own GDAL/PROJ/OpenCV in (DESIGN §2)
for name in ("opencv-python-headless", "pyogrio"):
    print(f"{name}<0")
'
