# @package _global_
# SSWC: smooth stiffness, lagrange contact (paper Section 3).
defaults:
  - override /stiffness: smooth
  - override /contact: lagrange
model: SSWC
