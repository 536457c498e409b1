"""Interoperation with the tools of the field: Groot2 monitoring, Foxglove recordings and live views."""
