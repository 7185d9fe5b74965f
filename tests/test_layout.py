"""Named layouts: offsets counted from one declaration, packing by name, mistakes refused."""

import numpy as np
import pytest

from sourceseek.designs import gekf_design, gekf_esc, robust
from sourceseek.kernels import COMMAND, S_OMEGA, S_V
from sourceseek.layout import Layout


def test_offsets_are_counted_in_order():
    a = Layout()
    assert (a.slot("x"), a.block("m", 4), a.slot("y"), a.slots("u", "v")) == (0, 1, 5, 6)
    assert a.size == 8 and a.names == ("x", "m", "y", "u", "v")
    assert a.offset("y") == 5 and a.offset("v") == 7


def test_a_layout_after_another_continues_it_and_keeps_its_names():
    base = Layout()
    base.slot("v")
    base.block("gekf", 30)
    own = Layout(after=base)
    assert own.slot("J") == 31 and own.names == ("v", "gekf", "J") and own.size == 32
    assert base.size == 31 and base.names == ("v", "gekf")  # the base is untouched


def test_mistakes_are_refused():
    a = Layout()
    a.slot("x")
    with pytest.raises(ValueError, match="'x' is declared twice"):
        a.slot("x")
    with pytest.raises(ValueError, match="width >= 1"):
        a.block("m", 0)


def test_pack_puts_each_value_in_its_slot_and_needs_every_name():
    a = Layout()
    a.slot("h")
    a.block("q", 2)
    a.slot("w")
    np.testing.assert_array_equal(a.pack(w=3.0, h=1.0, q=[7.0, 8.0]), [1.0, 7.0, 8.0, 3.0])
    with pytest.raises(ValueError, match=r"missing \{'w'\}"):
        a.pack(h=1.0, q=[0.0, 0.0])
    with pytest.raises(ValueError, match=r"unknown \{'z'\}"):
        a.pack(h=1.0, q=[0.0, 0.0], w=0.0, z=1.0)
    with pytest.raises(ValueError):  # a block's values must have its width
        a.pack(h=1.0, q=[0.0], w=0.0)


def test_every_design_state_starts_with_the_held_command():
    # then what a safety layer reports back (kernels.S_GUARD ...)
    assert (S_V, S_OMEGA) == (0, 1)
    # and the reading's age a caller that knows its stamp writes before each sample
    assert COMMAND.names == ("v", "omega", "guard", "guard_gap", "guard_bearing", "reading_age")
    for layout in (gekf_design.COMMON_STATE, gekf_esc.STATE, robust.STATE):
        assert layout.names[:6] == COMMAND.names


def test_packed_parameters_land_where_the_kernels_read_them():
    g = gekf_esc.GekfEsc(dither_frequency=7.0, turn_rate=2.5, stop_mode="never")
    assert g.p.size == gekf_esc.PARAMS.size
    assert g.p[gekf_esc.P_W] == 7.0 and g.p[gekf_esc.P_OMEGA] == 2.5
    assert g.p[gekf_design.P_STOPMODE] == gekf_design.STOP_NEVER
    r = robust.Robust(sample_time=0.1, max_speed=0.2, stop_mode="latch", stop_radius=0.07)
    assert r.p[robust.P_VMAX] == 0.2 and r.p[robust.P_RSTOP] == 0.07
    assert r.p[robust.P_STOPMODE] == gekf_design.STOP_LATCH  # the one table of stop modes
