//! pns-station: the monitoring station of a personal navigation and activity-monitoring system.
