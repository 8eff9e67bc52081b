"""Fleets: several vehicles over one terrain, planned, deconflicted in space and time, uploaded
and flown together."""
