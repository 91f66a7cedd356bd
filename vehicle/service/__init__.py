"""Running under systemd: readiness, status and a watchdog tied to the control loop's liveness."""

from vehicle.service.notifier import ServiceConfig, ServiceNotifier

__all__ = ["ServiceConfig", "ServiceNotifier"]
