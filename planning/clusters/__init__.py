"""Behaviour trajectory clusters (paper §4.3.2): primitive pairs cut into horizon-long candidates."""

from planning.clusters.behaviour_clusters import BehaviourClusters, ClusterInputError, nearest_bin
from planning.clusters.candidates import Candidates
from planning.clusters.cluster_config import ClusterConfig

__all__ = ["BehaviourClusters", "Candidates", "ClusterConfig", "ClusterInputError", "nearest_bin"]
