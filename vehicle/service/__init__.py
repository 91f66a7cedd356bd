"""Running under systemd: readiness, status and a watchdog tied to the control loop's liveness."""

from vehicle.service.notifier import ServiceNotifier
from vehicle.service.service_config import ServiceConfig

__all__ = ["ServiceConfig", "ServiceNotifier"]
