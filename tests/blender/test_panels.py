"""The sidebar panels draw every property they name (panels are not registered in background
mode, so their draw functions run here on a recording layout)."""

import types

import bpy
import pytest
from light_transfer.blender import panels, properties


class RecordingLayout:
    def __init__(self):
        self.props, self.operators, self.labels = [], [], []

    def prop(self, data, name, **_kw):
        assert name in data.bl_rna.properties, f"{type(data).__name__} has no property {name}"
        self.props.append(name)

    def operator(self, idname, **_kw):
        module, name = idname.split(".")
        assert getattr(getattr(bpy.ops, module), name).poll() in (True, False)
        self.operators.append(idname)

    def label(self, text="", **_kw):
        self.labels.append(text)

    def row(self, **_kw):
        return self

    def column(self, **_kw):
        return self


@pytest.mark.parametrize("sample", ["lampposts"])
def test_panels_draw_every_option_and_both_buttons(open_sample, sample):
    scene = open_sample(sample)
    layout = RecordingLayout()
    context = types.SimpleNamespace(scene=scene, window_manager=bpy.context.window_manager)
    for cls in panels.classes:
        cls.draw(types.SimpleNamespace(layout=layout, fields=getattr(cls, "fields", ())), context)
    assert {"light_transfer.transfer", "light_transfer.clear"} <= set(layout.operators)
    assert set(properties.OPTION_NAMES) <= set(layout.props)
    assert layout.props.count("light_transfer_method") == 2  # one per example part
