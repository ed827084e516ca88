# @package _global_
# NSWC: nonsmooth stiffness, lagrange contact (paper Section 3).
defaults:
  - override /stiffness: nonsmooth
  - override /contact: lagrange
model: NSWC
