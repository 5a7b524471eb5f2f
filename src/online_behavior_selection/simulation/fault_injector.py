"""The rospy node `fault_injector`: process faults of the ROS graph, on request.

A fault is asked for on /fault_injector/inject (std_msgs/String) as a scenario file writes its
action under `do`, e.g. `{kill_node: {node: /supervisor}}` or `{unload_nodelet: {manager:
/nodelet_manager, nodelet: /controller}}` (checked as a scenario's action is). kill_node shuts the
node down through its ROS API, as `rosnode kill` does (roslaunch respawns it if it may);
unload_nodelet calls the manager's unload service (a respawning loader loads it again). Each
request's outcome is one line on /fault_injector/result: `killed /x`, `unloaded /x (success
True)`, or `failed: <action>: <why>`.

In a simulated episode the simulator asks: its scenario runner decides when a fault fires (in sim
time, from the world's state), and it stamps each result line with its sim time on
/sim/disturbances for the episode record. Faults the simulator carries out itself (a silenced
topic, an occluded camera) are not asked for here: it owns those publishers, and they start and
end on exact samples.
"""

import threading
import xmlrpc.client

import rosgraph
import rospy
from nodelet.srv import NodeletUnload
from std_msgs.msg import String

from online_behavior_selection.common.config_check import ConfigError
from online_behavior_selection.simulation.scenario import parse_fault_request

UNLOAD_SERVICE_WAIT = 10.0  # wall s for the manager's unload service to appear


class FaultInjector:
    def __init__(self):
        self.name = rospy.get_name()
        self.pub_result = rospy.Publisher("/fault_injector/result", String, queue_size=20)
        rospy.Subscriber("/fault_injector/inject", String, self._on_request, queue_size=20)

    def _on_request(self, msg):
        try:
            action = parse_fault_request(msg.data, "/fault_injector/inject")
        except ConfigError as exc:
            self._report(f"failed: {exc}", error=True)
            return
        # On a thread: the node being shut down, or the manager, may take a while to answer,
        # and a second fault must not wait for the first.
        threading.Thread(target=self._inject, args=(action,), daemon=True).start()

    def _inject(self, a):
        try:
            if a["type"] == "kill_node":
                text = self.kill_node(a["node"])
            else:
                text = self.unload_nodelet(a["manager"], a["nodelet"])
        except Exception as exc:  # the graph goes on; the result says the fault did not happen
            self._report(f"failed: {a['type']}: {exc}", error=True)
            return
        self._report(text)

    def kill_node(self, node):
        uri = rosgraph.Master(self.name).lookupNode(node)
        xmlrpc.client.ServerProxy(uri).shutdown(self.name, "fault injection: scenario kill_node")
        return f"killed {node}"

    def unload_nodelet(self, manager, nodelet):
        unload = rospy.ServiceProxy(f"{manager}/unload_nodelet", NodeletUnload)
        unload.wait_for_service(UNLOAD_SERVICE_WAIT)
        ok = unload(name=nodelet).success
        return f"unloaded {nodelet} (success {ok})"

    def _report(self, text, error=False):
        (rospy.logerr if error else rospy.loginfo)(f"fault_injector: {text}")
        self.pub_result.publish(String(text))


def main():
    rospy.init_node("fault_injector")
    FaultInjector()
    rospy.spin()
