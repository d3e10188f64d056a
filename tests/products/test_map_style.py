"""The map raster's default style: magnitude (band 5) on a ramp scaled to the data."""

from __future__ import annotations

import re

from diphorm.core.products._maps import write_map_style


def test_style_beside_the_raster_scales_the_ramp(tmp_path):
    tif = tmp_path / "map_x.tif"
    tif.write_bytes(b"")
    qml = write_map_style(tif, 200.0)
    assert qml == tmp_path / "map_x.qml"
    text = qml.read_text()
    assert 'band="5"' in text and 'type="singlebandpseudocolor"' in text
    assert 'classificationMax="200"' in text
    values = [float(v) for v in re.findall(r'<item [^>]*value="([0-9.eE+-]+)"', text)]
    assert values == [0.0, 50.0, 100.0, 150.0, 200.0]
    assert 'label="150 mm"' in text
    # a number format option of the legend is not a class value: untouched
    assert 'value="6" name="decimals"' in text
    # no data at all: the shipped 0–1000 mm ramp
    assert 'classificationMax="1000"' in write_map_style(tmp_path / "m2.tif", 0.0).read_text()
