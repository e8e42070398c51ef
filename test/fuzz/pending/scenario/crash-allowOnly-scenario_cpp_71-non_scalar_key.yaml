# A mapping key that is no scalar (a list): Field::allowOnly reads every key as a string.
? [route]
: 1
map: builtin:overtaking
