# defect: the top level is a list, not a mapping
- format_version: 1
- name: x
