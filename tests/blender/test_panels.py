"""The sidebar panels and the Adjust Last Operation layout: every option is reachable, only the
fields of the methods in use are shown, splitting fields are greyed while splitting is off, the
texts fit the sidebar (panels are not registered in background mode, so their draw functions run
here on a recording layout; tests/gui checks them in a real window)."""

import types

import bpy
import pytest
from helpers import generated_lights
from light_transfer.blender import panels, properties

# Characters that fit at Blender's default sidebar width (tests/gui shows the real thing): a
# label beside a value gets 40 % of the ~250 px panel, a full-width label ~230 px.
SPLIT_LABEL_CHARS = 13
SLIDER_LABEL_CHARS = 20
LINE_CHARS = 36


class RecordingLayout:
    """Records prop(), operator() and label() calls with the active/enabled state of the
    sub-layout they were drawn in."""

    def __init__(self, record=None, active=True, split=False):
        self.record = record if record is not None else {"props": [], "operators": [],
                                                         "labels": []}
        self.active = active
        self.enabled = True
        self.use_property_split = split
        self.use_property_decorate = True
        self.scale_y = 1.0

    @property
    def props(self):
        return self.record["props"]

    @property
    def operators(self):
        return self.record["operators"]

    @property
    def labels(self):
        return self.record["labels"]

    def _state(self):
        return self.active and self.enabled

    def prop(self, data, name, text=None, **_kw):
        assert name in data.bl_rna.properties, f"{type(data).__name__} has no property {name}"
        label = data.bl_rna.properties[name].name if text is None else text
        self.props.append((name, self._state(), label, self.use_property_split))

    def operator(self, idname, text=None, **_kw):
        module, name = idname.split(".")
        op = getattr(getattr(bpy.ops, module), name)
        self.operators.append((idname, self._state(), text, op.poll()))
        return types.SimpleNamespace()

    def label(self, text="", **_kw):
        self.labels.append((text, self._state()))

    def progress(self, text="", **_kw):
        self.labels.append((text, self._state()))

    def separator(self, **_kw):
        pass

    def _child(self):
        return RecordingLayout(self.record, self._state(), self.use_property_split)

    def row(self, **_kw):
        return self._child()

    def column(self, **_kw):
        return self._child()


def draw_all(scene):
    layout = RecordingLayout()
    context = types.SimpleNamespace(scene=scene, window_manager=bpy.context.window_manager)
    for cls in panels.classes:
        if hasattr(cls, "poll") and not cls.poll(context):
            continue
        cls.draw(types.SimpleNamespace(layout=layout), context)
    return layout


def shown(layout):
    return {name: active for name, active, _label, _split in layout.props}


def test_panels_reach_every_option_and_both_buttons(open_sample):
    scene = open_sample("lampposts")  # Auto: both methods' fields shown
    scene.light_transfer.segment_example = True  # splitting fields active
    layout = draw_all(scene)
    ops = {idname: (active, poll) for idname, active, _text, poll in layout.operators}
    assert ops["light_transfer.transfer"] == (True, True)
    # Nothing made yet: Clear is drawn disabled, though its poll allows it.
    assert ops["light_transfer.clear"] == (False, True)
    assert set(properties.OPTION_NAMES) <= set(shown(layout))
    assert all(shown(layout)[name] for name in properties.OPTION_NAMES)
    assert [p[0] for p in layout.props].count("light_transfer_method") == 2  # one per part
    assert ("2 parts, 6 lights", True) in layout.labels


@pytest.mark.parametrize("method, hidden, label", [
    ("mst", panels.SYNTHESIS_FIELDS + panels.ADVANCED_SYNTHESIS, "Patterns: not in use"),
    ("synthesis", panels.MST_FIELDS + panels.ADVANCED_MST, "Light Strings: not in use"),
])
def test_only_the_fields_of_the_method_in_use_are_shown(open_sample, method, hidden, label):
    scene = open_sample("bridge")
    scene.light_transfer.method = method
    layout = draw_all(scene)
    names = shown(layout)
    assert not set(hidden) & set(names), f"{method}: {set(hidden) & set(names)} shown"
    assert {"resolution", "max_match_distance", "seed", "threads"} <= set(names)
    assert (label, False) in layout.labels  # greyed line saying why
    # A per-part override to the other method brings its fields back.
    other = "synthesis" if method == "mst" else "mst"
    for obj in scene.light_transfer.example.all_objects:
        if obj.type == "MESH":
            obj.light_transfer_method = other
    assert set(hidden) <= set(shown(draw_all(scene)))


def test_splitting_fields_are_greyed_while_splitting_is_off(open_sample):
    scene = open_sample("street")  # segment_targets off, segment_example off
    names = shown(draw_all(scene))
    assert names["segment_targets"] and names["segment_example"]
    assert not any(names[n] for n in panels.PARTS_FIELDS)
    scene.light_transfer.segment_targets = True
    names = shown(draw_all(scene))
    assert all(names[n] for n in panels.PARTS_FIELDS)


def test_texts_fit_the_default_sidebar_width(open_sample):
    scene = open_sample("street")
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    scene.light_transfer.target_source = "COLLECTION"
    layout = draw_all(scene)
    for name, _active, label, split in layout.props:
        limit = SPLIT_LABEL_CHARS if split else SLIDER_LABEL_CHARS
        assert len(label) <= limit, (name, label)
    for text, _active in layout.labels:
        assert len(text) <= LINE_CHARS, text
    for idname, _active, text, _poll in layout.operators:
        assert text is None or len(text) <= LINE_CHARS, (idname, text)


def test_clear_button_names_the_count_and_last_run_reads_the_scene(open_sample):
    scene = open_sample("lampposts")
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    count = len(generated_lights())
    layout = draw_all(scene)
    clear = [o for o in layout.operators if o[0] == "light_transfer.clear"]
    assert clear == [("light_transfer.clear", True, f"Clear {count} Lights", True)]
    run = scene.light_transfer.last_run
    assert run.valid and run.lights_created == count
    assert (f"{count} lights on 4 targets", True) in layout.labels
    assert (f"{count} lights created", True) in layout.labels


def test_redo_layout_draws_what_the_operator_holds(open_sample):
    scene = open_sample("bridge")
    op = types.SimpleNamespace(bl_rna=bpy.ops.light_transfer.transfer.get_rna_type(),
                               example="Example", targets="Targets", use_selected=False,
                               **{n: getattr(scene.light_transfer, n)
                                  for n in properties.OPTION_NAMES})
    layout = RecordingLayout()
    panels.draw_operator(layout, op)
    names = shown(layout)
    assert {"example", "targets", "method"} <= set(names)
    assert set(panels.MST_FIELDS + panels.ADVANCED_MST) <= set(names)  # the bridge is MST
    assert not set(panels.SYNTHESIS_FIELDS) & set(names)


def _fake_context(scene, preview, running):
    last = types.SimpleNamespace(preview=preview, running=running)
    return types.SimpleNamespace(scene=scene, window_manager=types.SimpleNamespace(
        light_transfer_last=last))


def test_polls_follow_the_run_and_the_preview(open_sample):
    """Real polls in real states: Transfer Lights is refused (and drawn greyed) while a run goes
    on and allowed again after; Apply and the Preview panel need the preview on, Apply also no
    run going on."""
    from light_transfer.blender import operators, preview

    scene = open_sample("lampposts")
    last = bpy.context.window_manager.light_transfer_last
    transfer, apply = bpy.ops.light_transfer.transfer, bpy.ops.light_transfer.apply_preview
    assert transfer.poll() is True and apply.poll() is False
    last.running = True  # what invoke() sets while the worker runs
    try:
        assert transfer.poll() is False and apply.poll() is False
        with pytest.raises(RuntimeError, match="poll"):
            bpy.ops.light_transfer.transfer()
        layout = draw_all(scene)
        ops = {idname: (active, poll) for idname, active, _text, poll in layout.operators}
        assert ops["light_transfer.transfer"] == (False, False)
        assert ("Esc cancels", False) in layout.labels
    finally:
        last.running = False
    assert transfer.poll() is True
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    layout = draw_all(scene)
    ops = {idname: (active, poll) for idname, active, _text, poll in layout.operators}
    assert ops["light_transfer.clear"] == (True, True)  # now there is something to clear
    # Turning the real preview on starts its computation, so the preview states are given to
    # the poll functions as a context.
    for on, running in [(False, False), (True, False), (True, True), (False, True)]:
        context = _fake_context(scene, on, running)
        assert panels.LIGHTTRANSFER_PT_preview.poll(context) is on
        assert preview.LIGHTTRANSFER_OT_apply_preview.poll(context) is (on and not running)
        assert operators.LIGHTTRANSFER_OT_transfer.poll(context) is (not running)
    assert operators.LIGHTTRANSFER_OT_transfer.poll(types.SimpleNamespace(
        scene=None, window_manager=bpy.context.window_manager)) is False


def test_a_failed_run_is_shown_as_its_sentence(open_sample):
    """The line under the button after a failure: the operator's one sentence, wrapped to the
    sidebar, never a traceback."""
    open_sample("lampposts")
    with pytest.raises(RuntimeError, match="Light Transfer"):
        bpy.ops.light_transfer.transfer(resolution=200_000)
    message = bpy.context.window_manager.light_transfer_last.message
    assert "resolution" in message and "\n" not in message
    labels = [text for text, _active in draw_all(bpy.context.scene).labels]
    start = labels.index("Last run failed:")
    lines = labels[start + 1:start + 1 + len(labels)]
    shown = " ".join(lines)
    assert shown.startswith(message), (shown, message)
    assert not any("Traceback" in text or "File \"" in text for text in labels)


def draw_last_run(scene):
    layout = RecordingLayout()
    context = types.SimpleNamespace(scene=scene, window_manager=bpy.context.window_manager)
    panels.LIGHTTRANSFER_PT_last_run.draw(types.SimpleNamespace(layout=layout), context)
    return [text for text, _active in layout.labels]


def test_last_run_draws_a_city_of_empties_as_one_entry(open_sample):
    scene = open_sample("lampposts")
    street = bpy.data.collections.new("Street")
    scene.collection.children.link(street)
    example = set(scene.light_transfer.example.all_objects)
    for obj in scene.objects:
        if obj.type == "MESH" and obj not in example:
            street.objects.link(obj)
    for i in range(30):  # parents that organise a city's target collection
        street.objects.link(bpy.data.objects.new(f"Parent {i:02d}", None))
    scene.light_transfer.target_source = "COLLECTION"
    scene.light_transfer.target_collection = street
    assert bpy.ops.light_transfer.transfer() == {"FINISHED"}
    run = scene.light_transfer.last_run
    assert run.skipped.count("not a mesh (empty)") == 30
    texts = draw_last_run(scene)
    assert run.targets_lit == 4 and "30 targets unlit" in texts
    assert "Parent 00, Parent 01, Parent 02 and 27 more" in " ".join(texts)
    assert len(texts) <= 12, texts  # with the unlit Ground; one line per empty drew 66
    assert all(len(text) <= LINE_CHARS for text in texts), texts


def test_last_run_draws_eight_reasons_then_counts_the_rest(open_sample):
    scene = open_sample("lampposts")
    skipped = "\n".join(f"Target {i}: reason number {i}" for i in range(11))
    properties.record_run(scene, {"lights_created": 0, "targets_lit": 0, "targets": 11,
                                  "skipped": skipped, "warnings": "", "seconds": 1.0,
                                  "preset": "Custom"})
    texts = draw_last_run(scene)
    assert [t for t in texts if t.endswith(": unlit")] == [f"Target {i}: unlit" for i in range(8)]
    assert texts[-1] == "and 3 more unlit"
