"""The tolerance study: the paper's Fig. 6 findings on a real gear train."""

import numpy as np
import pytest

from inerter.paper.tolerance import (band_departure, format_limits, imperfect_design, plot_map, tolerance_study,
                                        write_tables)
from inerter.constants import G
from inerter.errors import InputError
from inerter.io.tables import read_table


@pytest.fixture(scope="module")
def study():
    return tolerance_study(1.0, backlash=[0.0, 2e-5, 1e-3], friction=[0.0, 0.05], ratios=np.linspace(0.5, 3.5, 7),
                           amplitudes=(0.3 * G,))


def test_without_play_or_friction_the_study_is_the_ideal_devices_spectrum_of_eq_15(study):
    ideal = study.reference[0]["single_sigma1"]
    for channel, name in enumerate(("peak_u", "peak_total_acc", "peak_frame_force")):
        assert study.peaks[0, 0, 0, :, channel] == pytest.approx(getattr(ideal, name), rel=1e-4)
    assert np.all(band_departure(study, 0)[0, 0, 0] == 0.0)


def test_play_sets_the_teeth_rattling_and_raises_the_peak_tooth_force(study):
    # the rack and pinion meet across the gap at a relative speed: an impact, dv sqrt(k m_eq)
    assert np.all(study.peaks[0, 2, 0, :, 3] > 0.0)  # the teeth deflect into contact
    assert np.all(study.peaks[0, 0, 0, :, 3] == 0.0)  # rigid: no contact to deflect
    assert band_departure(study, 2)[0, 2, 0] > 0.5


def test_a_finding_that_fails_for_the_ideal_device_has_no_tolerance_and_the_limits_lie_on_the_grid(study):
    for limit in study.limits():
        if not limit.ideal:
            assert limit.backlash is None and limit.friction is None
        else:
            assert limit.backlash in (0.0, 2e-5, 1e-3) and limit.friction in (0.0, 0.05)
    assert "largest backlash [mm]" in format_limits(study)


def test_the_tables_read_back_and_the_map_is_drawn(study, tmp_path):
    paths = write_tables(study, tmp_path)
    table = read_table(paths[0])
    assert len(table.columns["mu"]) == 3 * 2 and table.units["backlash"] == "mm"
    assert list(read_table(paths[1]).columns["claim"]) == [x.claim for x in study.limits()]
    plot_map(study, tmp_path / "map.png")
    assert (tmp_path / "map.png").stat().st_size > 10_000


def test_the_imperfect_design_puts_the_play_in_the_rack_mesh_and_the_friction_on_every_mesh():
    from inerter.analysis.spectra import DesignFamily

    hardware = imperfect_design(DesignFamily(1.0).hardware(1.0), 1e-4, 0.05)
    stages = hardware.chains[0].stages
    assert stages[0].backlash == 1e-4 and all(s.backlash == 0.0 for s in stages[1:])
    assert all(s.mesh_friction == 0.05 for s in stages)


@pytest.mark.parametrize("kwargs, words", [
    (dict(backlash=[1e-4, 2e-4], friction=[0.0]), "backlash = [0.0001, 0.0002]: allowed rising values from 0"),
    (dict(backlash=[0.0], friction=[0.0, 2.0]), "friction = [0.0, 2.0]: allowed rising values from 0 up to 1"),
])
def test_a_grid_that_does_not_rise_from_zero_is_refused_in_one_line(kwargs, words):
    with pytest.raises(InputError, match=words.replace("[", r"\[").replace("]", r"\]")):
        tolerance_study(1.0, ratios=[2.0], amplitudes=(G,), **kwargs)
