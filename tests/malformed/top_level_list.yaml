# MISTAKE: the top level is a list instead of a mapping.
- name: top_level_list
- links: []
