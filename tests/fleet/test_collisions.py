"""summary.json's collisions block: the robots' contacts in physics motion, with times."""

from __future__ import annotations

from fleet.config import OutputConfig, RunConfig
from fleet.run import run
from fleet.run.runner import collisions


def test_a_physics_run_reports_its_contacts_and_a_teleport_run_says_it_measured_none(tmp_path):
    s = run(RunConfig(world="fig1", motion="physics", max_steps=2),
            OutputConfig(out_dir=tmp_path, run_id="p", no_record=True)).summary
    c = s["collisions"]
    assert c["measured"] is True and c["sample_period_steps"] == 4
    kinds = [k["kind"] for k in c["contacts"]]
    assert (c["robot_obstacle"], c["robot_wall"], c["robot_robot"]) == (
        kinds.count("obstacle"), kinds.count("wall"), kinds.count("robot"))
    for k in c["contacts"]:
        assert 0 <= k["start_s"] <= (k["end_s"] if k["end_s"] is not None else k["start_s"]) <= s["sim_time_s"]
    assert collisions(object()) == {"measured": False,
                                    "why": "teleport motion: robots are placed, not driven"}
