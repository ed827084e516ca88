# @package _global_
# NSNC: nonsmooth stiffness, noncontact contact (paper Section 3).
defaults:
  - override /stiffness: nonsmooth
  - override /contact: noncontact
model: NSNC
