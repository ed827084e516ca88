# @package _global_
# SSNC: smooth stiffness, noncontact contact (paper Section 3).
defaults:
  - override /stiffness: smooth
  - override /contact: noncontact
model: SSNC
