"""Names of the nodes behind a topic's endpoints, as the graph reports them."""

from __future__ import annotations

from collections.abc import Iterable

from rclpy.topic_endpoint_info import TopicEndpointInfo

UNKNOWN = '_NODE_NAME_UNKNOWN'      # an endpoint whose node's graph info has not arrived yet


def node_name(info: TopicEndpointInfo) -> str | None:
    """The fully qualified name of the endpoint's node, or None while the graph does not know it."""
    if info.node_name.startswith(UNKNOWN):
        return None
    return f'{info.node_namespace.rstrip("/")}/{info.node_name}'


def known_node_names(infos: Iterable[TopicEndpointInfo]) -> list[str]:
    """The names of the endpoints' nodes the graph knows already."""
    return [n for n in map(node_name, infos) if n is not None]
