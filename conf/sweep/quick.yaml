# @package _global_
# A few representative speeds [km/h].
speeds_kmh: [100, 150, 250, 320]
