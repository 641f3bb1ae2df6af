# expect: yaml-syntax
sequence: [unclosed
sol: 9
