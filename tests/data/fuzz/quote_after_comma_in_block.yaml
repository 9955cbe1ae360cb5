Cum
'ortss eno, 'c