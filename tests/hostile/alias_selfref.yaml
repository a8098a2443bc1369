# expect-exit: 2
# expect-message: alias '*r' refers to a node that contains it
# A sequence that contains itself.
name: alias_selfref
selfref: &r [*r]
