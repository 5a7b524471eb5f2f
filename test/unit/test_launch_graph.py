"""The package's nodes on the real WAM (launch/wam.launch) are those the simulator runs
(launch/sim.launch realtime:=true, the same wall-clock graph without lockstep): the same nodes
with the same executables, arguments, remaps and parameters, except where the FT stream comes
from (wam_node's unstamped /fts/fts_states, the simulator's stamped copy). Both include
launch/graph.launch; this keeps an edit to one of them from changing only one graph. Resolved
with roslaunch's own loader, nothing started."""

import pytest

rospkg = pytest.importorskip("rospkg")
roslaunch_config = pytest.importorskip("roslaunch.config")
roslaunch_xmlloader = pytest.importorskip("roslaunch.xmlloader")

PACKAGE_NODES = ("/supervisor", "/controller", "/safety_monitor", "/ball_detector")
# The FT source differs by design (graph.launch args wrench_topic and wrench_type).
FT_SOURCE_PARAMS = ("/supervisor/wrench_topic", "/supervisor/wrench_type")


def _load(launch_file, args):
    """roslaunch's resolved configuration of a launch file of this package."""
    path = f"{rospkg.RosPack().get_path('online_behavior_selection')}/launch/{launch_file}"
    config = roslaunch_config.ROSLaunchConfig()
    loader = roslaunch_xmlloader.XmlLoader(resolve_anon=False)
    loader.load(path, config, argv=[f"{k}:={v}" for k, v in args.items()], verbose=False)
    return config


def _graph(config):
    """(the package's nodes: executable, args, remaps; their parameters but the FT source)."""
    nodes = {
        n.namespace + n.name: (n.package, n.type, n.args, sorted(map(tuple, n.remap_args)))
        for n in config.nodes
        if n.namespace + n.name in PACKAGE_NODES
    }
    params = {
        key: p.value
        for key, p in config.params.items()
        if key.startswith(tuple(n + "/" for n in PACKAGE_NODES)) and key not in FT_SOURCE_PARAMS
    }
    return nodes, params


@pytest.mark.parametrize("task", ["drawer_opening", "ball_grasping"])
@pytest.mark.parametrize("method", ["reactive", "linear"])
def test_the_real_wam_runs_the_simulated_graph(task, method):
    wam = _load("wam.launch", {"task": task, "method": method})
    sim = _load("sim.launch", {"task": task, "method": method, "realtime": "true"})
    wam_nodes, wam_params = _graph(wam)
    sim_nodes, sim_params = _graph(sim)
    expected = {"/supervisor", "/controller", "/safety_monitor"}
    if task == "ball_grasping":
        expected.add("/ball_detector")
    assert set(wam_nodes) == expected
    assert wam_nodes == sim_nodes
    assert wam_params.keys() == sim_params.keys()
    differing = sorted(k for k in wam_params if wam_params[k] != sim_params[k])
    assert not differing, differing
    # and the FT source is the one each documents
    assert wam.params["/supervisor/wrench_topic"].value == "/fts/fts_states"
    assert sim.params["/supervisor/wrench_topic"].value == "/fts/wrench_stamped"
